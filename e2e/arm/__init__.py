"""Manipulation mapping: the arm's workspace image -> configuration-space mapper, its data and
supervision (dense, noisy, sparse), and its evaluation (``mapper``)."""
