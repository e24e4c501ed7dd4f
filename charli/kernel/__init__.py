"""Charli kernel package."""
