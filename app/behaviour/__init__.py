"""The behaviour manager (paper 000, Section II.D.6): validated actions into robot commands."""
