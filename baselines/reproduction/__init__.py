"""Reproduction of the paper's simulation and bench studies (``sbw-reproduce``)."""
