"""Studies: sessions grouped under a study, and each participant's schedule of conditions."""
