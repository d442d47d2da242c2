"""The field view's WebSocket as a test reads it: the next message of a type."""

import asyncio
import json


async def next_message(ws, kind: str, timeout: float = 10.0, where=None) -> dict:
    """The next message of type ``kind`` the server sends, and for which ``where`` holds
    if given (TimeoutError after ``timeout`` seconds)."""
    async def read():
        while True:
            message = json.loads((await ws.receive()).data)
            if message["type"] == kind and (where is None or where(message)):
                return message
    return await asyncio.wait_for(read(), timeout)
