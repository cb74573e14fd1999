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


def _text_bytes(m) -> bytes:
    t = m.text
    data = t.encode("utf-8") if isinstance(t, str) else bytes(t)
    return data.split(b"\x00", 1)[0]


class StatusTextReceiver:
    """Reassembles chunked STATUSTEXTs (the receiving side of :class:`StatusTextSender`).

    ``add(msg)`` returns the whole text (severity, text) when ``msg`` completes
    one, else None. A chunk lost on the way loses its text (it never completes:
    the next chunk after a gap discards what was gathered), as MAVProxy does.
    Texts from different senders (system, component) never mix.
    """

    def __init__(self) -> None:
        self._open: dict[tuple[int, int, int], tuple[int, int, list[bytes]]] = {}
        """(sysid, compid, id) -> (severity, next chunk_seq, chunks so far)."""

    def add(self, m) -> tuple[int, str] | None:
        data = _text_bytes(m)
        text_id = getattr(m, "id", 0) or 0
        if text_id == 0:
            return m.severity, data.decode("utf-8", "replace")
        key = (m.get_srcSystem(), m.get_srcComponent(), text_id)
        seq = getattr(m, "chunk_seq", 0)
        if seq == 0:
            got = (m.severity, 0, [])
        else:
            got = self._open.get(key)
            if got is None or got[1] != seq:
                self._open.pop(key, None)  # a chunk went missing: the text is lost
                return None
        severity, _, chunks = got
        chunks.append(data)
        if len(data) < TEXT_BYTES or seq + 1 >= MAX_CHUNKS:
            self._open.pop(key, None)
            return severity, b"".join(chunks).decode("utf-8", "replace")
        self._open[key] = (severity, seq + 1, chunks)
        return None


__all__ = ["MAX_CHUNKS", "StatusTextReceiver", "StatusTextSender", "TEXT_BYTES"]
