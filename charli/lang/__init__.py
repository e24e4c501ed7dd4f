"""Charli lang package."""
