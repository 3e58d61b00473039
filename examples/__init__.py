"""Examples of the user flow: train through gym.make and the wrappers, score on the leaderboard."""
