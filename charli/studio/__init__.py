"""Charli Studio: the script and the scene side by side in a local web page (`charli studio FILE`).

In data-flow order: `session` (the script on disk: reading, saving, conflicts),
`view` (the script's kernel at the current frame, drags, picks, highlights),
`mirror` (what the page holds of the scene, kept in step by the change report),
`protocol` (the messages and their binary packing), `connection` (one page's
WebSocket), `server` (the Starlette app under uvicorn, and its security).
`static/` is the built page (from `frontend/`, by `make studio-assets`).
"""
