"""The action moderator (paper 000, Section II.D.4)."""
