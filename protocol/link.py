"""MAVLink 2 over UDP: the one place sockets and threads meet the protocol.

Built on pymavlink ``mavutil`` (dialect ardupilotmega, MAVLink 2 forced):
pymavlink does packing, CRC and signing; this module adds what both our
processes need around it.

API::

    link = MavLink.listen("127.0.0.1", 0, source_system=1, source_component=1,
                          heartbeat=lambda: HeartbeatFields(...))   # vehicle
    link.local_port                      # the bound port (port 0 -> the OS's choice)
    link = MavLink.connect("127.0.0.1", port)                        # GCS (255/190)
    link.send(msg)                       # any pymavlink message object
    msg = link.recv(timeout_s=1.0)       # next message or None (wall-clock timeout)
    with link.subscribe() as sub:        # an extra, independent stream of every
        sub.recv(0.5)                    # received message (monitor threads, the
                                         # blocking mission/command helpers)
    link.close()                         # threads joined, socket closed

* Addresses: :func:`parse_address` is the one parser (pymavlink's forms).
  Listening side (``udpin:HOST:PORT``): replies go to every peer heard from,
  as ArduPilot's and pymavlink's UDP server do.  Connecting side
  (``udpout:HOST:PORT``): bound at once to an OS port so ``local_port`` is known.
  ``tcp:HOST:PORT``: a TCP client (ArduPilot SITL serves MAVLink on TCP
  5760 + 10 x instance), connection retried for ``tcp_connect_timeout_s`` (a
  vehicle started together with us is not listening yet); the stream is
  parsed across reads, and ``peer_closed`` tells that the vehicle hung up.
* The receive thread never dies: each UDP datagram is parsed on its own (so a
  truncated or junk datagram cannot swallow the next one), bad data is
  counted in ``stats`` and dropped, and any exception is caught and counted.
* ``heartbeat``: a ``HeartbeatFields`` or a callable returning one, sent every
  ``heartbeat_period_s`` (1 s) of wall time from a thread, so the vehicle can
  report its current mode/armed state.
* ``signing``: ``SigningConfig`` -> pymavlink ``setup_signing``; only the
  message ids in ``allow_unsigned_msgids`` pass unsigned (a vehicle:
  RADIO_STATUS only, as ArduPilot; a GCS also the vehicle's HEARTBEAT);
  replays (old timestamps) are rejected by pymavlink, and a stream's
  timestamp moves only once a packet's signature verifies (pymavlink stores
  it first; see ``_verify_before_storing``). ``set_signing`` changes it at run
  time (SETUP_SIGNING). ``load_signing_key(path=..., env_var=...)``: a
  passphrase hashed with sha256 exactly as MAVProxy's ``signing setup`` does.
  ``signing_key_from_spec("FILE"|"env"|"env:VAR", default_env_var)``: the
  same from a command-line ``--signing-key`` value (``sitl`` and ``gcs``).
* ``on_packet(direction, raw, unix_time_s)``: called for every packet sent
  (``'tx'``) and every valid packet received (``'rx'``; junk and rejected
  signatures are not packets), with the raw bytes including the signature:
  exactly what a .tlog record needs.  It is called from the sending thread or
  the receive thread, serialised by the link's lock; keep it short.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import io
import logging
import os
import queue
import select
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

# pymavlink picks the wire protocol when mavutil is imported and when a
# connection is made; MAVProxy's wp module and MAVSDK both need MAVLink 2.
os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import ardupilotmega as mavlink  # noqa: E402

from protocol.arg_types import SIGNING_KEY_SPEC as _SIGNING_KEY_SPEC  # noqa: E402

__all__ = [
    "GCS_HEARTBEAT",
    "GCS_UNSIGNED_OK",
    "HeartbeatFields",
    "LinkAddress",
    "LinkClosedError",
    "LinkStats",
    "MavLink",
    "SigningConfig",
    "Subscription",
    "VEHICLE_UNSIGNED_OK",
    "load_signing_key",
    "parse_address",
    "signing_key_from_passphrase",
    "signing_key_from_spec",
]

log = logging.getLogger(__name__)

PacketHook = Callable[[str, bytes, float], None]

_DEFAULT_QUEUE_SIZE = 10_000
_MAX_RESYNCS_PER_DATAGRAM = 16
_POLL_S = 0.05
_TCP_RETRY_S = 0.2
"""Between TCP connection attempts (a vehicle started together with us is not listening yet)."""

LINK_KINDS = ("udpout", "udpin", "tcp")
ADDRESS_FORMS = "udpout:HOST:PORT, udpin:HOST:PORT or tcp:HOST:PORT"


@dataclass(frozen=True)
class LinkAddress:
    """A MAVLink address in pymavlink's form: ``udpin:``/``udpout:``/``tcp:HOST:PORT``."""

    kind: str
    host: str
    port: int

    def __str__(self) -> str:
        return f"{self.kind}:{self.host}:{self.port}"


def parse_address(text: str, kinds: tuple[str, ...] = LINK_KINDS, resolve: bool = False) -> LinkAddress:
    """The project's one address parser (ValueError names what is wrong).

    pymavlink's forms: ``udpin:HOST:PORT`` listens (port 0: the OS picks one),
    ``udpout:HOST:PORT`` sends to a listener, ``tcp:HOST:PORT`` connects to a
    TCP server (ArduPilot SITL's 5760 + 10 x instance). pymavlink reads
    ``udp:`` and a bare ``HOST:PORT`` as *listening*, which is easily taken
    the other way round: they are refused with the explicit forms to use.
    ``kinds`` narrows what the caller accepts; ``resolve`` checks the host.
    """
    forms = ", ".join(f"{k}:HOST:PORT" for k in kinds)
    kind, sep, rest = text.partition(":")
    if kind in ("udp", "tcpin") or (sep and kind not in LINK_KINDS and rest.isdigit()):
        raise ValueError(f"address {text!r}: ambiguous (pymavlink reads it as listening); expected {forms}")
    if kind not in kinds or not sep:
        raise ValueError(f"address {text!r}: expected {forms}")
    host, sep, port_text = rest.rpartition(":")
    if not sep or not host:
        raise ValueError(f"address {text!r}: expected {kind}:HOST:PORT")
    try:
        port = int(port_text)
    except ValueError:
        raise ValueError(f"address {text!r}: port {port_text!r} is not a number") from None
    low = 0 if kind == "udpin" else 1
    if not low <= port <= 65535:
        raise ValueError(f"address {text!r}: port {port} outside {low}..65535")
    if resolve:
        try:
            socket.getaddrinfo(host, port, socket.AF_INET)
        except socket.gaierror:
            raise ValueError(f"address {text!r}: unknown host {host!r}") from None
    return LinkAddress(kind, host, port)



class LinkClosedError(RuntimeError):
    """Raised when sending on a link that has been closed."""


@dataclass(frozen=True)
class HeartbeatFields:
    """The HEARTBEAT fields a node reports; the defaults describe a ground station."""

    type: int = mavlink.MAV_TYPE_GCS
    autopilot: int = mavlink.MAV_AUTOPILOT_INVALID
    base_mode: int = 0
    custom_mode: int = 0
    system_status: int = mavlink.MAV_STATE_ACTIVE

    def to_msg(self) -> mavlink.MAVLink_heartbeat_message:
        return mavlink.MAVLink_heartbeat_message(
            self.type, self.autopilot, self.base_mode, self.custom_mode, self.system_status, 3
        )


GCS_HEARTBEAT = HeartbeatFields()


def signing_key_from_passphrase(passphrase: str) -> bytes:
    """The 32-byte key MAVProxy's ``signing setup|key PASSPHRASE`` derives: sha256 of the ASCII text.

    MAVProxy encodes the passphrase as ASCII (quote it there when it has
    spaces), so a non-ASCII one could never match a MAVProxy key: it is
    refused here with the reason.
    """
    if not passphrase:
        raise ValueError("signing passphrase: empty")
    if not passphrase.isascii():
        raise ValueError("signing passphrase: not ASCII (MAVProxy encodes it as ASCII)")
    return hashlib.sha256(passphrase.encode("ascii")).digest()


def load_signing_key(path: str | os.PathLike[str] | None = None, env_var: str | None = None) -> bytes:
    """The 32-byte signing key of a passphrase in a file or an environment variable.

    The passphrase (surrounding whitespace, e.g. the file's newline, stripped)
    is hashed exactly as MAVProxy's ``signing setup PASSPHRASE`` does, whatever
    its length: a file of 32 characters is a passphrase too, never a raw key,
    so the vehicle, ``gcs`` and MAVProxy given the same text share one key.
    Exactly one source must be given.
    """
    if (path is None) == (env_var is None):
        raise ValueError("load_signing_key: give exactly one of path= or env_var=")
    if path is not None:
        where = f"signing key file {os.fspath(path)}"
        try:
            with open(path, "rb") as f:
                raw = f.read()
        except OSError as e:
            raise ValueError(f"{where}: {e.strerror}") from e
        try:
            text = raw.decode("ascii").strip()
        except UnicodeDecodeError:
            raise ValueError(f"{where}: not an ASCII passphrase (MAVProxy's signing keys are "
                             "sha256 of an ASCII passphrase)") from None
        if not text:
            raise ValueError(f"{where}: empty")
    else:
        where = f"signing key: environment variable {env_var}"
        text = (os.environ.get(env_var or "") or "").strip()
        if not text:
            raise ValueError(f"{where} is not set or empty")
    try:
        return signing_key_from_passphrase(text)
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from None


SIGNING_KEY_SPEC = _SIGNING_KEY_SPEC
"""The metavar of a ``--signing-key`` option that :func:`signing_key_from_spec` reads."""


def signing_key_from_spec(spec: str, default_env_var: str) -> bytes:
    """The key a ``--signing-key FILE|env|env:VAR`` value names (ValueError says what is wrong).

    ``env`` reads the passphrase from ``default_env_var`` (each command has
    its own, e.g. ``SITL_SIGNING_KEY``), ``env:VAR`` from ``$VAR``, anything
    else is a passphrase file (see :func:`load_signing_key`).
    """
    if spec == "env":
        return load_signing_key(env_var=default_env_var)
    if spec.startswith("env:"):
        var = spec[len("env:"):]
        if not var:
            raise ValueError("signing key 'env:': give the variable's name, env:VAR")
        return load_signing_key(env_var=var)
    if not spec:
        raise ValueError("signing key: empty; give FILE, env or env:VAR")
    return load_signing_key(path=spec)


VEHICLE_UNSIGNED_OK: frozenset[int] = frozenset({mavlink.MAVLINK_MSG_ID_RADIO_STATUS})
"""What a signed vehicle accepts unsigned: only radio status, as ArduPilot
(``GCS_MAVLINK::accept_unsigned_callback``; the dialect here has no
RADIO_RC_CHANNELS). An unsigned HEARTBEAT must not count as the ground station."""

GCS_UNSIGNED_OK: frozenset[int] = VEHICLE_UNSIGNED_OK | {mavlink.MAVLINK_MSG_ID_HEARTBEAT}
"""A signed ground station also reads an unsigned vehicle's HEARTBEAT, to say that
signing does not match instead of "no vehicle"."""


@dataclass(frozen=True)
class SigningConfig:
    """MAVLink 2 signing for one link (pymavlink's implementation, see :class:`MavLink`)."""

    key: bytes
    sign_outgoing: bool = True
    allow_unsigned_msgids: frozenset[int] = VEHICLE_UNSIGNED_OK
    link_id: int | None = None
    initial_timestamp: int | None = None
    """Our first signing timestamp, 10 us units since 2015-01-01 (None: now), as SETUP_SIGNING."""

    def __post_init__(self) -> None:
        if not isinstance(self.key, bytes | bytearray) or len(self.key) != 32:
            raise ValueError("SigningConfig.key must be 32 bytes (use load_signing_key)")


def _verify_before_storing(mav: mavlink.MAVLink) -> None:
    """Make ``mav`` store a stream's timestamp only for a packet whose signature verifies.

    pymavlink's ``check_signature`` records the timestamp of a stream (link id,
    system, component) before it compares the signature, so one forged packet
    with a garbage signature and a timestamp far ahead (no key needed) makes
    every later genuine packet of that stream "old": the real ground station
    is locked out. ArduPilot (``mavlink_signature_check``) checks the signature
    first. Here the stream table is put back whenever the check fails.
    """
    check = mav.check_signature

    def checked(msgbuf: bytearray, src_system: int, src_component: int) -> bool:
        streams = mav.signing.stream_timestamps
        stream = (msgbuf[-13], src_system, src_component)
        before = streams.get(stream)
        ok = check(msgbuf, src_system, src_component)
        if not ok:
            if before is None:
                streams.pop(stream, None)
            else:
                streams[stream] = before
        return ok

    mav.check_signature = checked


@dataclass
class LinkStats:
    """Counters for what the link saw; read them, don't write them."""

    rx_packets: int = 0
    tx_packets: int = 0
    rx_bad: int = 0  # junk, bad CRC, truncated frames
    rx_rejected_signature: int = 0  # unsigned/badly signed/replayed while signing
    rx_errors: int = 0  # unexpected exceptions caught in the receive loop
    hook_errors: int = 0
    queue_dropped: int = 0  # messages dropped because a subscriber was not reading


def _check_port_free(device: str, host: str, port: int) -> None:
    """Fail clearly if the port is taken: pymavlink binds with SO_REUSEADDR,
    which on Linux lets a second UDP listener share the port silently."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        probe.bind((host, port))
    except OSError as e:
        raise OSError(e.errno, f"link {device}: {e.strerror}") from e
    finally:
        probe.close()


class Subscription:
    """An independent queue of every message the link receives from now on."""

    def __init__(self, owner: MavLink, maxsize: int) -> None:
        self._owner = owner
        self._queue: queue.Queue[Any] = queue.Queue(maxsize=maxsize)
        self.dropped = 0

    def _put(self, msg: Any) -> None:
        try:
            self._queue.put_nowait(msg)
        except queue.Full:
            # Drop the oldest: a slow reader loses history, never new state.
            try:
                self._queue.get_nowait()
            except queue.Empty:
                pass
            self.dropped += 1
            self._owner.stats.queue_dropped += 1
            try:
                self._queue.put_nowait(msg)
            except queue.Full:
                pass

    def recv(self, timeout_s: float | None = 0.0) -> Any | None:
        """The next message, or None after ``timeout_s`` wall seconds (None blocks)."""
        try:
            if timeout_s is not None and timeout_s <= 0:
                # a loop polls this thousands of times a second: no exception when empty
                return self._queue.get_nowait() if self._queue.qsize() else None
            return self._queue.get(timeout=timeout_s)
        except queue.Empty:
            return None

    def recv_match(self, condition: Callable[[Any], bool], timeout_s: float) -> Any | None:
        """The next message for which ``condition(msg)`` holds, discarding others."""
        deadline = time.monotonic() + timeout_s
        while True:
            left = deadline - time.monotonic()
            msg = self.recv(max(left, 0.0))
            if msg is not None and condition(msg):
                return msg
            if msg is None and left <= 0:
                return None

    def close(self) -> None:
        self._owner._unsubscribe(self)

    def __enter__(self) -> Subscription:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


@dataclass
class _Threads:
    rx: threading.Thread | None = None
    heartbeat: threading.Thread | None = None
    stop: threading.Event = field(default_factory=threading.Event)


class MavLink:
    """One MAVLink 2 UDP endpoint with a receive thread and an optional heartbeat."""

    def __init__(
        self,
        device: str,
        *,
        source_system: int = 255,
        source_component: int = mavlink.MAV_COMP_ID_MISSIONPLANNER,
        heartbeat: HeartbeatFields | Callable[[], HeartbeatFields] | None = None,
        heartbeat_period_s: float = 1.0,
        signing: SigningConfig | None = None,
        on_packet: PacketHook | None = None,
        queue_size: int = _DEFAULT_QUEUE_SIZE,
        tcp_connect_timeout_s: float = 10.0,
    ) -> None:
        try:
            address = parse_address(device)
        except ValueError as e:
            raise ValueError(f"link device: {e}") from None
        kind, host, port = address.kind, address.host, address.port
        if not (1 <= source_system <= 255 and 0 <= source_component <= 255):
            raise ValueError(f"link ids {source_system}/{source_component}: system 1..255, component 0..255")
        if heartbeat_period_s <= 0:
            raise ValueError(f"heartbeat_period_s = {heartbeat_period_s}: must be > 0")

        self.device = device
        self.source_system = source_system
        self.source_component = source_component
        self.stats = LinkStats()
        self._on_packet = on_packet
        self._heartbeat = heartbeat
        self._heartbeat_period_s = heartbeat_period_s
        self._lock = threading.RLock()
        self._subs_lock = threading.Lock()
        self._closed = False
        self._threads = _Threads()

        if kind == "udpin" and port != 0:
            _check_port_free(device, host, port)
        self.is_stream = kind == "tcp"
        """A TCP byte stream (frames may span reads), not one datagram per read."""
        self.peer_closed = False
        """The TCP peer closed the connection (a vehicle that stopped)."""
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # pymavlink prints each TCP retry
                self._conn = mavutil.mavlink_connection(
                    str(address),
                    source_system=source_system,
                    source_component=source_component,
                    dialect="ardupilotmega",
                    retries=max(1, round(tcp_connect_timeout_s / _TCP_RETRY_S)),
                    reconnect_delay=_TCP_RETRY_S,
                )
        except OSError as e:
            raise OSError(e.errno, f"link {device}: {e.strerror or e}") from e
        self._mav = self._conn.mav
        self._sock = self._conn.port
        if kind == "udpout":
            # Bind now so our port is known (tests, logs) before the first send.
            self._sock.bind(("", 0))
        self.local_port: int = self._sock.getsockname()[1]
        self.is_listening = kind == "udpin"
        self.address = address

        _verify_before_storing(self._mav)
        if signing is not None:
            self.set_signing(signing)

        self._subs: list[Subscription] = []
        self._default = self.subscribe(queue_size)

        self._threads.rx = threading.Thread(
            target=self._rx_loop, name=f"mavlink-rx:{self.local_port}", daemon=True
        )
        self._threads.rx.start()
        if heartbeat is not None:
            self._threads.heartbeat = threading.Thread(
                target=self._heartbeat_loop, name=f"mavlink-hb:{self.local_port}", daemon=True
            )
            self._threads.heartbeat.start()

    # -- constructors -----------------------------------------------------
    @classmethod
    def listen(cls, host: str = "127.0.0.1", port: int = 14550, **kwargs: Any) -> MavLink:
        """A listening link (``udpin``) that answers every peer it hears; port 0 = OS choice."""
        return cls(f"udpin:{host}:{port}", **kwargs)

    @classmethod
    def connect(cls, host: str, port: int, **kwargs: Any) -> MavLink:
        """A connecting link (``udpout``) to a listening peer."""
        return cls(f"udpout:{host}:{port}", **kwargs)

    # -- public API -------------------------------------------------------
    @property
    def mav(self) -> mavlink.MAVLink:
        """pymavlink's MAVLink object (for ``*_encode`` helpers; send through ``send``)."""
        return self._mav

    @property
    def peers(self) -> list[tuple[str, int]]:
        """Addresses replies go to: every peer heard (listening) or the destination."""
        if self.is_listening:
            return sorted(self._conn.clients)
        return [self._conn.destination_addr]

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def signing_key(self) -> bytes | None:
        """The key this link signs and checks with (None: no signing)."""
        key = self._mav.signing.secret_key
        return None if key is None else bytes(key)

    def set_signing(self, signing: SigningConfig | None) -> None:
        """Start, change or stop signing (SETUP_SIGNING on the vehicle); streams seen so far are forgotten."""
        with self._lock:
            if signing is None:
                self._conn.disable_signing()
            else:
                allowed = signing.allow_unsigned_msgids
                self._conn.setup_signing(
                    bytes(signing.key),
                    sign_outgoing=signing.sign_outgoing,
                    allow_unsigned_callback=lambda _mav, msgid: msgid in allowed,
                    initial_timestamp=signing.initial_timestamp,
                    link_id=signing.link_id,
                )
            self._mav.signing.stream_timestamps.clear()

    def send(self, msg: Any) -> None:
        """Pack (and sign) ``msg`` with our ids and send it; the tx hook sees the bytes."""
        with self._lock:
            if self._closed:
                raise LinkClosedError(f"link {self.device} is closed")
            self._mav.send(msg)
            self.stats.tx_packets += 1
            self._call_hook("tx", bytes(msg.get_msgbuf()), time.time())

    def recv(self, timeout_s: float | None = 0.0) -> Any | None:
        """The next received message (default stream), or None after ``timeout_s``."""
        return self._default.recv(timeout_s)

    @property
    def since_open(self) -> Subscription:
        """The default stream: every message since the link opened (what ``recv`` reads), so a
        reader that must see exactly what the ``on_packet`` hook logged misses none of the first
        packets (a later ``subscribe`` starts after them). One reader only."""
        return self._default

    def subscribe(self, maxsize: int = _DEFAULT_QUEUE_SIZE) -> Subscription:
        """A new stream that gets every message received from now on."""
        sub = Subscription(self, maxsize)
        with self._subs_lock:
            self._subs.append(sub)
        return sub

    def close(self) -> None:
        """Stop the threads, wait for them, close the socket. Safe to call twice."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        self._threads.stop.set()
        for t in (self._threads.heartbeat, self._threads.rx):
            if t is not None and t is not threading.current_thread():
                t.join(timeout=5.0)
        try:
            self._conn.close()
        except OSError:
            pass

    def __enter__(self) -> MavLink:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    # -- internals --------------------------------------------------------
    def _unsubscribe(self, sub: Subscription) -> None:
        with self._subs_lock:
            if sub in self._subs:
                self._subs.remove(sub)

    def _call_hook(self, direction: str, raw: bytes, t_s: float) -> None:
        if self._on_packet is None:
            return
        try:
            self._on_packet(direction, raw, t_s)
        except Exception:
            self.stats.hook_errors += 1
            log.exception("on_packet hook failed (%s)", direction)

    def _rx_loop(self) -> None:
        stop = self._threads.stop
        while not stop.is_set():
            try:
                readable, _, _ = select.select([self._sock], [], [], _POLL_S)
                if not readable:
                    continue
                for _ in range(256):  # drain what is queued, then look at `stop` again
                    data = self._read_datagram()
                    if not data:
                        break
                    self._handle_datagram(data)
            except Exception:
                # Never let the receive loop die; count and carry on.
                self.stats.rx_errors += 1
                log.exception("receive loop error on %s", self.device)
                stop.wait(0.01)

    def _read_datagram(self) -> bytes:
        if self.is_stream:
            return self._read_stream()
        try:
            # mavudp.recv also records the peer for replies, in the set a send iterates: under the
            # lock, or a new peer arriving during a send stops the link ("Set changed size").
            with self._lock:
                data = self._conn.recv()
        except OSError as e:
            if e.errno in (errno.EAGAIN, errno.EWOULDBLOCK, errno.ECONNREFUSED, errno.EMSGSIZE):
                return b""
            raise
        return bytes(data) if data else b""

    def _read_stream(self) -> bytes:
        """What the TCP peer sent since the last read (b"" when nothing is waiting or it closed)."""
        if self.peer_closed:
            self._threads.stop.wait(_POLL_S)
            return b""
        try:
            with self._lock:
                data = self._conn.port.recv(65536)
        except OSError as e:
            if e.errno in (errno.EAGAIN, errno.EWOULDBLOCK):
                return b""
            if e.errno in (errno.ECONNRESET, errno.EPIPE, errno.EBADF):
                self.peer_closed = True
                return b""
            raise
        if not data:
            self.peer_closed = True  # EOF: select said readable and nothing came
        return bytes(data)

    def _handle_stream(self, data: bytes) -> None:
        """Bytes of a TCP stream: pymavlink's parser keeps a frame split across reads."""
        now = time.time()
        good: list[Any] = []
        with self._lock:
            self._parse_into(data, now, good)
        self._deliver(good)

    def _parse_into(self, data: bytes, now: float, good: list[Any]) -> None:
        """Parse ``data`` with the link's parser (lock held): good messages stamped, logged and
        appended to ``good``; bad data and bad signatures counted."""
        try:
            msgs = self._mav.parse_buffer(data) or []
        except Exception:
            msgs = []
            self.stats.rx_bad += 1
        for m in msgs:
            if isinstance(m, mavlink.MAVLink_bad_data):
                if "signature" in str(getattr(m, "reason", "")):
                    self.stats.rx_rejected_signature += 1
                else:
                    self.stats.rx_bad += 1
                continue
            m._timestamp = now
            good.append(m)
            self.stats.rx_packets += 1
            self._call_hook("rx", bytes(m.get_msgbuf()), now)

    def _reset_parser(self) -> None:
        """Start each datagram with an empty parser, so one bad datagram cannot poison the next.

        pymavlink has no public reset; these are MAVLink.__init__'s own buffer
        fields (pymavlink 2.4.x, pinned in pyproject.toml).
        """
        mav = self._mav
        mav.buf = bytearray()
        mav.buf_index = 0
        mav.expected_length = mavlink.HEADER_LEN_V1 + 2
        mav.have_prefix_error = False

    def _handle_datagram(self, data: bytes) -> None:
        if self.is_stream:
            self._handle_stream(data)
            return
        now = time.time()
        good: list[Any] = []
        with self._lock:
            pending = data
            for _ in range(_MAX_RESYNCS_PER_DATAGRAM):
                self._reset_parser()
                self._parse_into(pending, now, good)
                left = self._mav.buf_len()
                if left <= 0:
                    break
                # An incomplete frame is left: junk that looked like a start
                # marker (a datagram never splits a packet).  Resync after it.
                self.stats.rx_bad += 1
                start = self._mav.buf_index
                pending = bytes(self._mav.buf[start + 1 :])
                if not pending:
                    break
            self._reset_parser()
        self._deliver(good)

    def _deliver(self, good: list[Any]) -> None:
        if good:
            with self._subs_lock:
                subs = list(self._subs)
            for m in good:
                for sub in subs:
                    sub._put(m)

    def _heartbeat_loop(self) -> None:
        stop = self._threads.stop
        while not stop.is_set():
            try:
                hb = self._heartbeat() if callable(self._heartbeat) else self._heartbeat
                if hb is not None:
                    self.send(hb.to_msg())
            except LinkClosedError:
                return
            except Exception:
                log.exception("heartbeat failed on %s", self.device)
            stop.wait(self._heartbeat_period_s)
