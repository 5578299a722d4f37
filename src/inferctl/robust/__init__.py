"""Robust inferential control: structured singular value, skewed mu, D-K iteration (thesis Ch. 7)."""
