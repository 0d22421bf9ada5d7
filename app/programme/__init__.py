"""The programme database: the NHS Couch-to-5K runs and their segments."""
