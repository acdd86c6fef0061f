"""Figures (matplotlib) and the one colour palette. Nothing below this layer imports it."""
