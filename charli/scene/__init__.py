"""Charli scene package."""
