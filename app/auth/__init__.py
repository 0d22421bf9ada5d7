"""Staff accounts, sign-in and role checks."""
