"""``K_exp`` for a MIMO loop: the SISO experimental controller once per collocated loop (issue 20).

The thesis's ``K_exp`` (eq. 4.19, :func:`~inferctl.design.kexp.design_kexp`) closes the loop
``u = a1 = a3``, ``y = (s1 + s3)/2``.  For a selection of ``m`` inputs and ``p`` measured
outputs (:class:`~inferctl.plant.channels.Channels`) each measured output is paired with the
input whose actuator pattern it overlaps most (the sensors of the beam sit at the actuators, so
this is the collocated pairing: ``s1 -> a1``, ``s3 -> a3``; an input no output pairs with, e.g.
``a2`` at the centre, gets no feedback).  Each pair gets the same SISO ``K_exp``: with
``a1 = K s1``, ``a3 = K s3`` the translation ``a1 + a3 = 2 K (s1 + s3)/2`` is the thesis's loop
``u = K y`` on each actuator, so the translational crossover is the SISO one.  The controller is
``u = -K_exp y + r_u`` in the sign of :meth:`~inferctl.plant.twin_channels.ChannelTwin.run_closed_loop`.
"""

from __future__ import annotations

import control
import numpy as np

from inferctl.errors import DataError
from inferctl.plant.channels import Channels

__all__ = ["collocated_pairs", "kexp_per_loop"]


def collocated_pairs(channels: Channels) -> tuple[tuple[int, int], ...]:
    """Pair each measured output with the input whose actuator pattern it overlaps most.

    Parameters
    ----------
    channels : Channels
        The selection (``T_u`` of shape (3, m), ``C_y`` of shape (p, 3)).

    Returns
    -------
    tuple of (int, int)
        ``(input j, output i)`` per measured output, in output order.

    Raises
    ------
    DataError
        If two outputs pick the same input, or an output overlaps no input (not collocated).

    Examples
    --------
    >>> collocated_pairs(Channels.preset("over_actuated"))
    ((0, 0), (2, 1))
    """
    Tu = channels.input_matrix / np.linalg.norm(channels.input_matrix, axis=0)
    Cy = channels.output_matrix / np.linalg.norm(channels.output_matrix, axis=1)[:, None]
    overlap = np.abs(Cy @ Tu)                                     # (p, m)
    pairs: list[tuple[int, int]] = []
    for i, row in enumerate(overlap):
        j = int(np.argmax(row))
        if row[j] <= 1e-12:
            raise DataError(f"channels {channels.name!r}: measured output "
                            f"{channels.output_names[i]!r} is not collocated with any input; "
                            "K_exp per loop needs a sensor at an actuator")
        if any(j == jj for jj, _ in pairs):
            raise DataError(f"channels {channels.name!r}: measured outputs "
                            f"{channels.output_names[next(ii for jj, ii in pairs if jj == j)]!r} and "
                            f"{channels.output_names[i]!r} both pair with input "
                            f"{channels.input_names[j]!r}")
        pairs.append((j, i))
    return tuple(pairs)


def kexp_per_loop(K: control.StateSpace, pairs: tuple[tuple[int, int], ...], n_inputs: int,
                  n_outputs: int) -> control.StateSpace:
    """Return the block-diagonal ``m x p`` controller with the SISO ``K`` on every pair.

    Parameters
    ----------
    K : control.StateSpace
        SISO controller (e.g. ``ExperimentalController.K_discrete``).
    pairs : tuple of (int, int)
        ``(input j, output i)``, from :func:`collocated_pairs`.
    n_inputs, n_outputs : int
        ``m`` (controller outputs) and ``p`` (controller inputs).

    Returns
    -------
    control.StateSpace
        ``len(pairs)`` copies of ``K``'s states; row ``j`` of a pair reads column ``i``.

    Raises
    ------
    DataError
        For a non-SISO ``K``, no pair, or a pair index out of range.

    Examples
    --------
    >>> K = control.ss([[0.5]], [[1.0]], [[0.2]], [[1.0]], 1e-3)
    >>> Km = kexp_per_loop(K, ((0, 0), (2, 1)), 3, 2)
    >>> Km.noutputs, Km.ninputs, Km.nstates
    (3, 2, 2)
    """
    if (K.noutputs, K.ninputs) != (1, 1):
        raise DataError(f"K must be SISO, got {K.noutputs}x{K.ninputs}")
    if not pairs:
        raise DataError("kexp_per_loop needs at least one (input, output) pair")
    for j, i in pairs:
        if not (0 <= j < n_inputs and 0 <= i < n_outputs):
            raise DataError(f"pair (input {j}, output {i}) outside {n_inputs} inputs, "
                            f"{n_outputs} outputs")
    A, B, C, D = (np.asarray(x, dtype=float) for x in (K.A, K.B, K.C, K.D))
    n, k = A.shape[0], len(pairs)
    As = np.kron(np.eye(k), A)
    Bs = np.zeros((n * k, n_outputs))
    Cs = np.zeros((n_inputs, n * k))
    Ds = np.zeros((n_inputs, n_outputs))
    for b, (j, i) in enumerate(pairs):
        Bs[b * n:(b + 1) * n, i] = B[:, 0]
        Cs[j, b * n:(b + 1) * n] = C[0]
        Ds[j, i] = D[0, 0]
    return control.ss(As, Bs, Cs, Ds, K.dt)
