"""Extensions beyond the paper: the null-space posture of a redundant arm and the online payload estimate."""
