"""The Khepera protocol codec: exact encodings, strict refusals, and the issue's property:
any reply the emulator can garble is parsed correctly or refused, never a wrong reading."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.plugins.khepera_serial.faults import (
    GARBLE_OPS,
    Trigger,
    cut_short,
    garble,
    out_of_range_reply,
    wrong_reply,
)
from cambrain.plugins.khepera_serial.protocol import (
    ADC,
    LF,
    POSITION,
    SPECS,
    Command,
    ProtocolError,
    encode_reply,
    parse_command,
    parse_reply,
    to_units,
)

READING_COMMANDS = ("N", "O", "H", "Y", "D", "G", "L")


def values_for(letter: str) -> st.SearchStrategy:
    spec = SPECS[letter]
    if spec.floats:
        return st.tuples(*[st.floats(-1e6, 1e6, allow_nan=False)] * spec.floats)
    return st.tuples(*[st.integers(lo, hi) for lo, hi in spec.reply])


def first_line(data: bytes) -> bytes | None:
    """What the backend's reader takes: bytes up to the first LF (None: it times out)."""
    end = data.find(LF)
    return None if end < 0 else data[: end + 1]


def test_commands_encode_as_the_robot_expects():
    assert Command("D", (3, -3)).encode() == b"D,3,-3\n"
    assert Command("N").encode() == b"N\n"
    assert Command("L", (1, 2)).encode() == b"L,1,2\n"
    assert str(Command("G", (0, 0))) == "G,0,0"


def test_replies_end_in_cr_lf_with_the_lower_case_letter():
    assert encode_reply("N", range(8)) == b"n,0,1,2,3,4,5,6,7\r\n"
    assert encode_reply("D") == b"d\r\n"
    assert parse_reply("D", b"d\r\n") == ()
    assert parse_reply("H", b"h,-12,40\r\n") == (-12, 40)
    assert parse_reply("B", b"b,5.02,5.02\r\n") == "5.02,5.02"


@pytest.mark.parametrize(("letter", "line", "kind"), [
    ("N", b"n,1,2,3,4,5,6,7\r\n", "short"),  # 7 values
    ("N", b"n,1,2,3,4,5,6,7,8,9\r\n", "garbled"),  # 9 values
    ("N", b"n,1,2,3,4,5,6,7,8\n", "short"),  # CR lost
    ("N", b"n,1,2,3,4,5,6,7,8", "short"),  # no line end
    ("N", b"o,1,2,3,4,5,6,7,8\r\n", "wrong_command"),
    ("N", b"n,1,2,3,4,5,6,7,1024\r\n", "out_of_range"),
    ("N", b"n,1,2,3,4,5,6,7,-1\r\n", "out_of_range"),
    ("N", b"n,01,2,3,4,5,6,7,8\r\n", "garbled"),  # leading zero
    ("N", b"n,-0,2,3,4,5,6,7,8\r\n", "garbled"),
    ("N", b"n,+1,2,3,4,5,6,7,8\r\n", "garbled"),
    ("N", b"n, 1,2,3,4,5,6,7,8\r\n", "garbled"),
    ("N", b"n,,2,3,4,5,6,7,8\r\n", "garbled"),
    ("N", b"n1,2,3,4,5,6,7,8\r\n", "garbled"),
    ("D", b"d,\r\n", "garbled"),
    ("D", b"\r\n", "garbled"),
    ("H", b"h,2147483648,0\r\n", "out_of_range"),
    ("Y", b"y,1.5,2.5,nan\r\n", "garbled"),
    ("Y", b"y,1.5,2.5,1e+99\r\n", "out_of_range"),
    ("B", b"b\r\n", "garbled"),
])
def test_a_bad_reply_is_refused_with_its_kind(letter, line, kind):
    with pytest.raises(ProtocolError) as info:
        parse_reply(letter, line)
    assert info.value.kind == kind, str(info.value)


def test_commands_parse_strictly():
    assert parse_command(b"D,10,-10") == Command("D", (10, -10))
    assert parse_command(b"N\r") == Command("N")  # a terminal's CR is tolerated
    for bad in (b"D,1", b"D,1,2,3", b"D,128,0", b"d,1,1", b"Q", b"N,", b"D,1,x", b""):
        with pytest.raises(ProtocolError):
            parse_command(bad)


def test_speeds_round_to_whole_units_half_away_from_zero_and_clamp():
    assert [to_units(v, 10) for v in (0.0, 3.9, 4.0, -4.0, 60.0, -60.0, 79.9, 500.0)] == \
        [0, 0, 1, -1, 8, -8, 10, 10]
    assert to_units(-1000.0, 10) == -10


def test_fault_specs_parse_and_hit_the_commands_they_name():
    import numpy as np
    rng = np.random.default_rng(0)
    t = Trigger.parse("N@2,5")
    assert t.letter == "N" and [n for n in range(1, 8) if t.hits(n, rng)] == [2, 5]
    assert [n for n in range(1, 10) if Trigger.parse("%3").hits(n, rng)] == [3, 6, 9]
    assert Trigger.parse("p1").hits(1, rng)
    for bad in ("", "x", "%0", "Q@3", "p2", "3,,4"):
        with pytest.raises(ValueError):
            Trigger.parse(bad)


@given(data=st.data(), letter=st.sampled_from(READING_COMMANDS))
def test_encoded_replies_round_trip(data, letter):
    values = data.draw(values_for(letter))
    assert parse_reply(letter, encode_reply(letter, values)) == values


@settings(max_examples=400)
@given(data=st.data(), letter=st.sampled_from(READING_COMMANDS),
       op=st.sampled_from((*GARBLE_OPS, "short", "wrong", "out_of_range")),
       position=st.integers(0, 1 << 30), noise=st.integers(0, 1 << 30))
def test_a_garbled_reply_is_parsed_correctly_or_refused(data, letter, op, position, noise):
    """The issue's property, over every fault the emulator can put on a reply."""
    values = data.draw(values_for(letter))
    reply = encode_reply(letter, values)
    if op in GARBLE_OPS:
        sent = garble(reply, op, position, noise)
    elif op == "short":
        sent = cut_short(reply, position)
    elif op == "wrong":
        sent = wrong_reply(letter, values)
    else:
        sent = out_of_range_reply(letter, values, position) or reply
    line = first_line(sent)
    if line is None:
        return  # no line end: the reader times out ("short"), nothing is parsed
    try:
        parsed = parse_reply(letter, line)
    except ProtocolError:
        return
    assert parsed == values, (reply, sent)


@settings(max_examples=400)
@given(letter=st.sampled_from(READING_COMMANDS), line=st.binary(max_size=60))
def test_any_bytes_give_a_valid_reading_or_a_protocol_error(letter, line):
    try:
        values = parse_reply(letter, line + b"\r\n")
    except ProtocolError:
        return
    spec = SPECS[letter]
    if spec.floats:
        assert len(values) == spec.floats
    else:
        assert len(values) == len(spec.reply)
        assert all(lo <= v <= hi for v, (lo, hi) in zip(values, spec.reply, strict=True))


def test_ranges_are_the_devices():
    assert ADC == (0, 1023) and POSITION == (-(2**31), 2**31 - 1)
