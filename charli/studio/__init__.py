"""Charli studio package."""
