"""STATUSTEXT with MAVLink 2 chunking: a text longer than one message's 50 bytes.

MAVLink 2 splits a long text into STATUSTEXT messages that share a non-zero
``id`` and count ``chunk_seq`` from 0; a chunk shorter than 50 bytes ends the
text (MAVProxy reassembles on exactly that rule, so a text whose length is a
multiple of 50 gets one empty closing chunk). A text of at most 50 bytes is
one message with ``id`` 0, as ArduPilot sends it. Chunks end on UTF-8
character boundaries, so every chunk decodes on its own.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

TEXT_BYTES = 50
"""STATUSTEXT.text is char[50]."""
MAX_CHUNKS = 256
"""chunk_seq is a uint8: longer texts are cut after this many chunks."""


def _chunks(data: bytes) -> list[bytes]:
    out: list[bytes] = []
    i = 0
    while i < len(data) and len(out) < MAX_CHUNKS:
        j = min(i + TEXT_BYTES, len(data))
        while j < len(data) and j > i and (data[j] & 0xC0) == 0x80:
            j -= 1  # never start the next chunk inside a UTF-8 sequence
        out.append(data[i:j])
        i = j
    if out and len(out[-1]) == TEXT_BYTES and len(out) < MAX_CHUNKS:
        out.append(b"")
    return out


class StatusTextSender:
    """Builds STATUSTEXT messages; owns the id counter that ties a long text's chunks together."""

    def __init__(self) -> None:
        self._next_id = 1

    def messages(self, severity: int, text: str) -> list[mavlink.MAVLink_statustext_message]:
        data = text.encode("utf-8")
        if len(data) <= TEXT_BYTES:
            return [mavlink.MAVLink_statustext_message(severity, data, 0, 0)]
        text_id = self._next_id
        self._next_id = self._next_id % 0xFFFF + 1  # 1..65535: 0 means "not chunked"
        return [mavlink.MAVLink_statustext_message(severity, c, text_id, k)
                for k, c in enumerate(_chunks(data))]


__all__ = ["MAX_CHUNKS", "StatusTextSender", "TEXT_BYTES"]
