"""A Foxglove WebSocket protocol client for tests, on the `websockets` package, and rosbags decoding.

Speaks the protocol as the Foxglove app does (subprotocol foxglove.sdk.v1, the name foxglove-sdk
servers use for the protocol first published as foxglove.websocket.v1): reads serverInfo and the
advertised channels, subscribes, and splits binary message-data frames (opcode 0x01, u32
subscription id, u64 log time, payload). The payloads are decoded by rosbags from the advertised
ros2msg schema text alone, not by anything of the project.
"""
import asyncio
import json
import struct

SUBPROTOCOL = 'foxglove.sdk.v1'
MESSAGE_DATA = 0x01


async def connect(url: str, **options):
    import websockets
    return await websockets.connect(url, subprotocols=[SUBPROTOCOL], ping_interval=None, max_size=None, **options)


async def channels(ws, wanted: set[str], timeout_s: float = 20.0) -> tuple[dict, dict]:
    """serverInfo and topic -> advertised channel, once every wanted topic is advertised."""
    info, advertised = None, {}
    async with asyncio.timeout(timeout_s):
        while info is None or not wanted <= set(advertised):
            message = json.loads(await ws.recv())
            if message['op'] == 'serverInfo':
                info = message
            elif message['op'] == 'advertise':
                advertised.update({c['topic']: c for c in message['channels']})
    return info, advertised


async def subscribe(ws, advertised: dict, topics) -> dict:
    """Subscription id -> channel of each topic."""
    subscriptions = {i: advertised[t] for i, t in enumerate(sorted(topics), start=1)}
    await ws.send(json.dumps({'op': 'subscribe',
                              'subscriptions': [{'id': i, 'channelId': c['id']} for i, c in subscriptions.items()]}))
    return subscriptions


def message_data(frame: bytes) -> tuple[int, int, bytes]:
    """(subscription id, log time ns, payload) of a binary message-data frame."""
    assert frame[0] == MESSAGE_DATA, f'opcode {frame[0]:#x}'
    subscription, log_time = struct.unpack_from('<IQ', frame, 1)
    return subscription, log_time, frame[13:]


async def receive_until_closed(ws, subscriptions: dict) -> dict:
    """topic -> [(log time, payload)] of every message frame until the server closes."""
    import websockets
    got = {c['topic']: [] for c in subscriptions.values()}
    try:
        async for frame in ws:
            if isinstance(frame, bytes):
                subscription, log_time, payload = message_data(frame)
                got[subscriptions[subscription]['topic']].append((log_time, payload))
    except websockets.ConnectionClosedError:
        pass
    return got


def typestore_of(channels) -> object:
    """A rosbags typestore holding exactly the types of the advertised schemas."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.EMPTY)
    for channel in channels:
        assert channel['encoding'] == 'cdr' and channel['schemaEncoding'] == 'ros2msg', channel
        store.register(get_types_from_msg(channel['schema'], channel['schemaName']))
    return store


def same_values(a, b, path='') -> None:
    """Two decoded rosbags messages hold the same values, field by field (arrays element-wise)."""
    import numpy as np
    if hasattr(a, '__dataclass_fields__'):
        assert type(a).__name__ == type(b).__name__, path
        for name in a.__dataclass_fields__:
            same_values(getattr(a, name), getattr(b, name), f'{path}.{name}')
    elif isinstance(a, np.ndarray):
        assert np.array_equal(a, b), path
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            same_values(x, y, f'{path}[{i}]')
    else:
        assert a == b, path


async def receive_all(ws, counts: dict) -> None:
    """Read and count (messages, bytes) every message frame until the server closes."""
    import websockets
    try:
        async for frame in ws:
            if isinstance(frame, bytes):
                counts['messages'] += 1
                counts['bytes'] += len(frame)
    except websockets.ConnectionClosedError:
        pass
