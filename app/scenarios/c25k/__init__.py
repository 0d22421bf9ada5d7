"""The Couch-to-5K robot coach of paper 000."""
