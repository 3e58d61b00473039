"""Agents v3: one agent for every leaderboard group (issue 31)."""
