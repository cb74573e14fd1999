"""STATUSTEXT chunking (MAVLink 2 id / chunk_seq), read back through real pymavlink packing."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.statustext import StatusTextSender

M = mavlink


def _wire(msgs):
    mav = M.MAVLink(None, srcSystem=1, srcComponent=1)
    return [mav.parse_buffer(m.pack(mav))[0] for m in msgs]


def _reassemble(msgs) -> str:
    """MAVProxy's rule: chunks share an id; one shorter than 50 characters ends the text."""
    out = ""
    for m in msgs:
        out += m.text
        if len(m.text) != 50 or m.id == 0:
            break
    return out


def test_short_text_is_one_message_with_id_0():
    (m,) = _wire(StatusTextSender().messages(M.MAV_SEVERITY_INFO, "Reached command #3"))
    assert (m.text, m.id, m.chunk_seq) == ("Reached command #3", 0, 0)


def test_long_text_is_chunked_with_one_id_and_counted_chunks():
    sender = StatusTextSender()
    text = "Return ~3.4 min, ~12.5% of 55.0%; SmartRTL: 812 m home, trail 1450 m, 3 shortcuts"
    msgs = _wire(sender.messages(M.MAV_SEVERITY_CRITICAL, text))
    assert len(msgs) == 2 and {m.id for m in msgs} == {1}
    assert [m.chunk_seq for m in msgs] == [0, 1]
    assert _reassemble(msgs) == text
    nxt = _wire(sender.messages(M.MAV_SEVERITY_INFO, "x" * 51))
    assert {m.id for m in nxt} == {2}


def test_a_multiple_of_50_bytes_ends_with_an_empty_chunk():
    msgs = _wire(StatusTextSender().messages(M.MAV_SEVERITY_INFO, "a" * 100))
    assert [len(m.text) for m in msgs] == [50, 50, 0]
    assert _reassemble(msgs) == "a" * 100
