"""The nonogram tutor of paper 001: puzzles, the user model, Exp3 support and the protocol."""
