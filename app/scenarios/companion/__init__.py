"""The activity companion of paper 002: photos, videos and music, preferences learned per user."""
