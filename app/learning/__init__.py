"""Generic learners: adapted KNN, MLP, dual learner. Pure, no I/O, nothing of treadmills."""
