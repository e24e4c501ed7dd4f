"""Charli render package."""
