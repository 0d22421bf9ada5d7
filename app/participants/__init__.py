"""Participants and their user record (paper 000, Section II.D, "User Record")."""
