"""The low-level pong.v1 client: one ZeroMQ DEALER connection to one pong-server.

Shares no code with the C++ client (client/include/pong/client/client.h): it speaks the wire protocol of
proto/pong/v1/pong.proto directly with pyzmq and the generated pong_pb2 messages.

Every receive waits at most `timeout_ms` (zmq poll) and then raises PongTimeout naming the
endpoint; after a timeout the socket is replaced, so a late reply can never be mistaken for
the answer to a later request. Requests are not retried (a Step is not idempotent). A Client
is not thread-safe: use one per thread.
"""

import zmq
from google.protobuf.message import DecodeError

from pong.v1 import pong_pb2

from .observation_batch import ObservationBatch
from .errors import PongError, PongTimeout

DEFAULT_ENDPOINT = "tcp://127.0.0.1:5555"
DEFAULT_STREAM_ENDPOINT = "tcp://127.0.0.1:5556"

_Z85_ALPHABET = frozenset(
    "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#")


def _read_key(key, what):
    """A Z85 CURVE key (40 characters, as bytes) from Z85 text or the path of a key file
    (pong-keygen's PREFIX.key or PREFIX.pub: the first line that is not blank or a comment).
    """
    text = key.decode() if isinstance(key, bytes) else str(key)
    if len(text) == 40 and set(text) <= _Z85_ALPHABET:
        return text.encode()
    try:
        with open(text, encoding="ascii") as f:
            lines = [line.strip() for line in f]
    except (OSError, UnicodeDecodeError) as e:
        raise PongError("%s %r is neither a Z85 key (40 characters) nor a readable key file: %s"
                        % (what, text, e)) from None
    for line in lines:  # "#" is a Z85 character: a comment is a "#" line that is no key
        if len(line) == 40 and set(line) <= _Z85_ALPHABET:
            return line.encode()
        if line and not line.startswith("#"):
            break
    raise PongError("the %s file %r holds no Z85 key (40 characters on one line, as "
                    "pong-keygen writes them)" % (what, text))


def _curve_keys(server_public_key, client_secret_key):
    """(server public, client public, client secret) Z85 bytes for a CURVE socket, or None for
    a plain one (both keys None)."""
    if server_public_key is None and client_secret_key is None:
        return None
    if server_public_key is None or client_secret_key is None:
        raise PongError("CURVE needs both server_public_key (the server's PREFIX.pub) and "
                        "client_secret_key (this client's PREFIX.key), or neither")
    server = _read_key(server_public_key, "server_public_key")
    secret = _read_key(client_secret_key, "client_secret_key")
    try:
        public = zmq.curve_public(secret)
    except zmq.ZMQError as e:
        raise PongError("client_secret_key is not a CURVE secret key: %s" % e) from None
    return server, public, secret


def _apply_curve(socket, keys):
    """Makes `socket` a CURVE client with `keys` from _curve_keys (nothing when None)."""
    if keys is not None:
        socket.curve_serverkey, socket.curve_publickey, socket.curve_secretkey = keys


# Requests in flight at once when run_batch sends one request per item (a server without the
# "batch" capability), and Batch requests in flight when a batch is split: enough to keep the
# server busy while replies are parsed, far below the server's reply queue limits.
_ITEMS_IN_FLIGHT = 64
_BATCHES_IN_FLIGHT = 2
# The key of Request.batch on the wire: the varint of field 17 << 3 | 2 (length-delimited).
_BATCH_TAG = b"\x8a\x01"


def step_item(world_id, action, full_frame=False):
    """A pong_pb2.BatchItem that steps world `world_id` with `action`, a wire pong_pb2.Action
    value (ACTION_UP = 1, ...), for Client.run_batch; full_frame asks a ROW_DELTA world's frame
    whole (Step.full_frame)."""
    item = pong_pb2.BatchItem()
    item.step.world_id = world_id
    item.step.action = action
    item.step.full_frame = full_frame
    return item


def reset_item(world_id, seed=None):
    """A pong_pb2.BatchItem that starts a new episode of world `world_id` (reseeding it first
    when seed is not None), for Client.run_batch."""
    item = pong_pb2.BatchItem()
    item.reset.world_id = world_id
    if seed is not None:
        item.reset.seed = seed
    return item


def make_config(config):
    """A pong.v1.WorldConfig from None, a WorldConfig, or a dict of field overrides.

    Dict keys are WorldConfig field names (e.g. {"max_steps": 50, "pixel_noise": 0.001});
    an unknown name raises PongError listing the valid ones.
    """
    if config is None:
        return pong_pb2.WorldConfig()
    if isinstance(config, pong_pb2.WorldConfig):
        return config
    message = pong_pb2.WorldConfig()
    fields = pong_pb2.WorldConfig.DESCRIPTOR.fields_by_name
    for name, value in dict(config).items():
        if name not in fields:
            raise PongError("unknown WorldConfig field %r; valid fields: %s"
                            % (name, ", ".join(sorted(fields))))
        setattr(message, name, value)
    return message


class _SocketOwner:
    """One ZeroMQ socket on a shared or private context: close() and use as a context manager.
    Subclasses set self.endpoint, self._context, self._own_context and self._socket."""

    def close(self):
        """Closes the socket (and the private context). Idempotent."""
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None
        if self._own_context and self._context is not None:
            self._context.term()
            self._context = None

    @property
    def closed(self):
        return self._socket is None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class Client(_SocketOwner):
    """A connection to a pong-server's request socket, handshaken on construction.

    Args:
        endpoint: the server's request endpoint, e.g. "tcp://127.0.0.1:5555".
        timeout_ms: the longest any call waits for its reply, milliseconds (> 0).
        client_name: sent in the handshake, shown in the server's log.
        context: a zmq.Context to share; None = the client owns a private one.
        server_public_key, client_secret_key: CURVE (docs/SECURITY.md), each a path to a key
            file of pong-keygen (the server's PREFIX.pub, this client's PREFIX.key) or the Z85
            key itself; both None = a plain connection.

    Raises PongTimeout when nothing answers the handshake ("authentication failed or server
    unreachable at ENDPOINT" with CURVE keys: a refused key looks like silence), PongError
    when the server refuses it (e.g. ERROR_CODE_VERSION_MISMATCH) or a key does not read.
    """

    def __init__(self, endpoint=DEFAULT_ENDPOINT, timeout_ms=5000, client_name="pong_client",
                 context=None, server_public_key=None, client_secret_key=None):
        if timeout_ms <= 0:
            raise ValueError("timeout_ms must be > 0, got %r" % (timeout_ms,))
        self._curve = _curve_keys(server_public_key, client_secret_key)
        self.endpoint = endpoint
        self.timeout_ms = int(timeout_ms)
        self._own_context = context is None
        self._context = zmq.Context() if context is None else context
        self._socket = None
        self._next_id = 1
        self._step = pong_pb2.Request()  # reused for every Step: no per-step allocation
        self._open_socket()
        request = pong_pb2.Request()
        request.handshake.protocol_version = pong_pb2.PROTOCOL_VERSION_1
        request.handshake.client_name = client_name
        try:
            self.server_info = self.call(request).handshake
        except BaseException:
            self.close()
            raise

    # -- connection -----------------------------------------------------------------------

    def _open_socket(self):
        self._socket = self._context.socket(zmq.DEALER)
        self._socket.setsockopt(zmq.LINGER, 0)
        _apply_curve(self._socket, self._curve)
        self._socket.connect(self.endpoint)

    # -- requests -------------------------------------------------------------------------

    def send(self, request):
        """Sends `request` without waiting, assigning and returning its request_id.

        Several requests may be sent before their replies are received (pipelining).
        """
        if self._socket is None:
            raise PongError("client for %s is closed" % self.endpoint, endpoint=self.endpoint)
        request.request_id = self._next_id
        self._next_id += 1
        try:
            self._socket.send(request.SerializeToString(), zmq.NOBLOCK)
        except zmq.Again:
            raise PongTimeout("server unavailable at %s: send queue full" % self.endpoint,
                              endpoint=self.endpoint) from None
        return request.request_id

    def receive(self, what="reply"):
        """The next reply (a pong_pb2.Response), waiting at most timeout_ms.

        Raises PongTimeout (and replaces the socket, dropping every pending request) when
        none arrives in time. Error replies are returned, not raised; see call().
        """
        if self._socket is None:
            raise PongError("client for %s is closed" % self.endpoint, endpoint=self.endpoint)
        return self._parse(self._receive_data(what))

    def _parse(self, data):
        """The pong_pb2.Response in `data`; PongError when it is none."""
        try:
            return pong_pb2.Response.FromString(data)
        except DecodeError:
            raise PongError("protocol error from %s: a %d-byte reply that is not a "
                            "pong.v1.Response" % (self.endpoint, len(data)),
                            endpoint=self.endpoint) from None

    def _receive_data(self, what):
        """The next reply's bytes (a buffer over the received message), as receive()."""
        if not self._socket.poll(self.timeout_ms, zmq.POLLIN):
            self._socket.close(linger=0)
            self._open_socket()
            if self._curve is not None:
                raise PongTimeout(
                    "authentication failed or server unreachable at %s: no %s within %d ms "
                    "over CURVE; check that server_public_key is the server's public key (the "
                    ".pub of its --curve-secret-key), that this client's public key is in the "
                    "server's --authorized-keys, and that pong-server is running there"
                    % (self.endpoint, what, self.timeout_ms), endpoint=self.endpoint)
            raise PongTimeout("server unavailable at %s: no %s within %d ms"
                              % (self.endpoint, what, self.timeout_ms), endpoint=self.endpoint)
        return self._socket.recv(copy=False).buffer

    def call(self, request):
        """Sends `request` and returns its reply; raises PongError for an error reply.

        The reply must echo the request's id (a server that could not parse the request
        answers with id 0 and an error, which is raised as that error).
        """
        kind = request.WhichOneof("kind") or "request"
        request_id = self.send(request)
        response = self.receive(what="reply to %s" % kind)
        if response.WhichOneof("result") == "error":
            raise PongError.from_wire(response.error, self.endpoint, kind)
        if response.request_id != request_id:
            raise PongError("protocol error from %s: reply to %s has request_id %d, expected %d"
                            % (self.endpoint, kind, response.request_id, request_id),
                            endpoint=self.endpoint)
        return response

    def _expect(self, response, field, kind):
        if response.WhichOneof("result") != field:
            raise PongError("protocol error from %s: %s answered with %r, expected %r"
                            % (self.endpoint, kind, response.WhichOneof("result"), field),
                            endpoint=self.endpoint)
        return getattr(response, field)

    # -- the protocol's operations --------------------------------------------------------

    def create_world(self, config=None, seed=0, encoding=pong_pb2.FRAME_ENCODING_PACKED_BITS,
                     tick_rate_hz=0.0):
        """Creates a world; returns its pong_pb2.WorldSpec.

        config: None, a WorldConfig or a dict of overrides (see make_config); seed: the
        world's RNG seed (uint64); tick_rate_hz: 0 = lock-step, > 0 = real time.
        """
        request = pong_pb2.Request()
        create = request.create_world
        create.config.CopyFrom(make_config(config))
        create.seed = seed
        create.encoding = encoding
        create.tick_rate_hz = tick_rate_hz
        return self._expect(self.call(request), "create_world", "create_world").spec

    def reset(self, world_id, seed=None):
        """Starts a new episode (reseeding first when seed is not None); returns the
        pong_pb2.Observation holding its first frame."""
        request = pong_pb2.Request()
        request.reset.world_id = world_id
        if seed is not None:
            request.reset.seed = seed
        return self._expect(self.call(request), "observation", "reset")

    def step(self, world_id, action, full_frame=False):
        """Takes one step with `action`, a wire pong_pb2.Action value (ACTION_UP = 1, ...);
        returns the pong_pb2.Observation. full_frame: on a ROW_DELTA world, the frame whole (a
        ROW_RUNS key frame) instead of the rows that changed (Step.full_frame)."""
        request = self._step
        request.step.world_id = world_id
        request.step.action = action
        request.step.full_frame = full_frame
        return self._expect(self.call(request), "observation", "step")

    @property
    def max_batch_items(self):
        """Items one Batch request may carry: the server's max_batch_items when it lists the
        "batch" capability, else 0 (run_batch then sends one request per item)."""
        info = self.server_info
        limit = info.max_batch_items
        return limit if limit and "batch" in info.capabilities else 0

    def run_batch(self, items):
        """Runs the resets and steps `items` (pong_pb2.BatchItem, see step_item and
        reset_item) in order and returns one result per item, in item order: the item's
        pong_pb2.Observation, or the PongError the server answered that item with (returned,
        not raised: an item's error does not fail the others).

        A server with the "batch" capability gets Batch requests of at most max_batch_items
        items each (a longer list is split, the parts pipelined); any other server gets one
        Reset or Step request per item, pipelined. Both give the same results.

        Raises PongError when a whole request fails (the server rejected a Batch, or a reply
        does not answer its request), after every reply in flight has been received, and
        PongTimeout when the server does not answer.
        """
        encoded = []
        for index, item in enumerate(items):
            if not isinstance(item, pong_pb2.BatchItem) or item.WhichOneof("kind") is None:
                raise ValueError("batch item %d must be a pong_pb2.BatchItem holding a reset or "
                                 "a step (see step_item, reset_item), got %r" % (index, item))
            encoded.append(item.SerializeToString())
        return self.run_encoded_batch(encoded)

    def run_encoded_batch(self, encoded_items):
        """run_batch for items given serialized (each a BatchItem's SerializeToString()): for a
        caller that sends the same few items again and again, e.g. a step of each world with
        each action, and serializes each once."""
        encoded_items = list(encoded_items)
        limit = self.max_batch_items
        if not limit:
            items = [pong_pb2.BatchItem.FromString(item) for item in encoded_items]
            responses = self._pipeline([_item_request(item) for item in items],
                                       [item.WhichOneof("kind") for item in items],
                                       _ITEMS_IN_FLIGHT)
            return [PongError.from_wire(response.error, self.endpoint, _item_kind(item))
                    if response.WhichOneof("result") == "error"
                    else self._expect(response, "observation", _item_kind(item))
                    for item, response in zip(items, responses)]
        chunks = _chunks(encoded_items, limit)
        responses = self._pipeline([_batch_request(serialize_batch(chunk)) for chunk in chunks],
                                   ["batch"] * len(chunks), _BATCHES_IN_FLIGHT)
        for response in responses:
            if response.WhichOneof("result") == "error":
                raise PongError.from_wire(response.error, self.endpoint, "batch")
        return [result for chunk, response in zip(chunks, responses)
                for result in self._batch_results(
                    response, len(chunk),
                    lambda index, chunk=chunk: pong_pb2.BatchItem.FromString(chunk[index]))]

    def run_observation_batch(self, encoded_items):
        """run_encoded_batch for a caller that wants arrays: the observations of all the items
        as one ObservationBatch (observation_batch.py), in item order. Raises the PongError the
        server answered the first failing item with (every item still ran), and what
        run_batch raises. See run_serialized_batches."""
        encoded_items = list(encoded_items)
        limit = self.max_batch_items
        if not limit:
            return _observations(self.run_encoded_batch(encoded_items))
        return self.run_serialized_batches([(serialize_batch(chunk), len(chunk))
                                            for chunk in _chunks(encoded_items, limit)])

    def run_serialized_batches(self, batches):
        """Runs Batch requests given serialized and returns the observations of all their
        items as one ObservationBatch, in order: `batches` holds (data, count) pairs, data a
        serialized pong_pb2.Batch of `count` items (serialize_batch), at most max_batch_items
        each (for a server with the "batch" capability). The requests are pipelined.

        Raises the PongError the server answered the first failing item with (every item
        still ran), and what run_batch raises.
        """
        # Each reply is read by the compiled reader when every item is an Observation, else
        # parsed by pong_pb2 (an error, an item's error, a malformed reply).
        replies = self._exchange([_batch_request(data) for data, _ in batches],
                                 ["batch"] * len(batches), _BATCHES_IN_FLIGHT)
        read = [ObservationBatch.from_reply(reply, request_id, count)
                for (request_id, reply), (_, count) in zip(replies, batches)]
        responses = [None if batch is not None else self._checked(reply, request_id, "batch")
                     for batch, (request_id, reply) in zip(read, replies)]
        for response in responses:
            if response is not None and response.WhichOneof("result") == "error":
                raise PongError.from_wire(response.error, self.endpoint, "batch")
        return ObservationBatch.concatenate(
            [batch if batch is not None else _observations(self._batch_results(
                response, count,
                lambda index, data=data: pong_pb2.Batch.FromString(data).items[index]))
             for batch, response, (data, count) in zip(read, responses, batches)])

    def _batch_results(self, response, count, item):
        """The results of `response`, a successful reply to a Batch of `count` items: one
        Observation or PongError per item; item(i) is item i (a pong_pb2.BatchItem), read
        only to name a failed item in its error."""
        replies = self._expect(response, "batch", "batch").results
        if len(replies) != count:
            raise PongError("protocol error from %s: a batch of %d items answered with %d "
                            "results" % (self.endpoint, count, len(replies)),
                            endpoint=self.endpoint)
        return [reply.observation if reply.WhichOneof("result") == "observation"
                else PongError.from_wire(reply.error, self.endpoint, _item_kind(item(index)))
                for index, reply in enumerate(replies)]

    def _pipeline(self, requests, kinds, in_flight):
        """Sends `requests` (serialized Requests without a request_id, which each gets here)
        with at most `in_flight` unanswered at once; returns their replies in order, each
        checked to echo its request's id (after every reply has been received)."""
        return [self._checked(reply, request_id, kind) for (request_id, reply), kind
                in zip(self._exchange(requests, kinds, in_flight), kinds)]

    def _exchange(self, requests, kinds, in_flight):
        """_pipeline's (request_id, reply bytes) pairs, the replies not yet parsed."""
        replies = []
        ids = []
        for request in requests:
            if len(ids) - len(replies) == in_flight:
                replies.append(self._receive_data("reply to %s" % kinds[len(replies)]))
            ids.append(self._send_serialized(request))
        while len(replies) < len(requests):
            replies.append(self._receive_data("reply to %s" % kinds[len(replies)]))
        return list(zip(ids, replies))

    def _send_serialized(self, request):
        """send() for a serialized Request without a request_id: the id's field is put first
        (protobuf reads fields in any order)."""
        if self._socket is None:
            raise PongError("client for %s is closed" % self.endpoint, endpoint=self.endpoint)
        request_id = self._next_id
        self._next_id += 1
        try:
            self._socket.send(b"\x08" + _varint(request_id) + request, zmq.NOBLOCK)
        except zmq.Again:
            raise PongTimeout("server unavailable at %s: send queue full" % self.endpoint,
                              endpoint=self.endpoint) from None
        return request_id

    def _checked(self, reply, request_id, kind):
        """The pong_pb2.Response in the bytes `reply`, checked to answer request
        `request_id`."""
        response = self._parse(reply)
        if response.request_id != request_id:
            raise PongError("protocol error from %s: reply to %s has request_id %d, expected %d"
                            % (self.endpoint, kind, response.request_id, request_id),
                            endpoint=self.endpoint)
        return response

    def close_world(self, world_id):
        """Closes a world; its id becomes unknown to the server."""
        request = pong_pb2.Request()
        request.close_world.world_id = world_id
        self._expect(self.call(request), "close_world", "close_world")

    def close_worlds(self, world_ids):
        """Closes many worlds with pipelined CloseWorld requests; returns the PongError of
        each world the server refused to close (e.g. NOT_FOUND), in order. Raises
        PongTimeout when the server does not answer."""
        requests = []
        for world_id in world_ids:
            request = pong_pb2.Request()
            request.close_world.world_id = world_id
            requests.append(request)
        return [PongError.from_wire(response.error, self.endpoint, "close_world")
                for response in self._pipeline([r.SerializeToString() for r in requests],
                                               ["close_world"] * len(requests),
                                               _ITEMS_IN_FLIGHT)
                if response.WhichOneof("result") == "error"]

    def list_worlds(self):
        """The server's open worlds and statistics (pong_pb2.ListWorldsReply)."""
        request = pong_pb2.Request()
        request.list_worlds.SetInParent()
        return self._expect(self.call(request), "list_worlds", "list_worlds")

    def get_ground_truth(self, world_id):
        """The world's true state (pong_pb2.GroundTruth), for tests and tools only; needs a
        server started with --ground-truth (else PongError PERMISSION_DENIED)."""
        request = pong_pb2.Request()
        request.get_ground_truth.world_id = world_id
        return self._expect(self.call(request), "ground_truth", "get_ground_truth")


def _chunks(items, limit):
    """`items` in consecutive lists of at most `limit`."""
    return [items[begin:begin + limit] for begin in range(0, len(items), limit)]


def _observations(results):
    """The ObservationBatch of run_batch's results; raises the first one's error."""
    for result in results:
        if isinstance(result, PongError):
            raise result
    return ObservationBatch.from_observations(results)


def _item_request(item):
    """The serialized Reset or Step request (without request_id) that `item` holds."""
    request = pong_pb2.Request()
    kind = item.WhichOneof("kind")
    getattr(request, kind).CopyFrom(getattr(item, kind))
    return request.SerializeToString()


def serialize_batch(encoded_items):
    """The serialized pong_pb2.Batch of serialized BatchItems: field 1 repeating each item."""
    return b"".join(b"\x0a" + _varint(len(item)) + item for item in encoded_items)


def _batch_request(data):
    """The serialized Request (without request_id) holding the serialized Batch `data`: field
    17 of Request."""
    return _BATCH_TAG + _varint(len(data)) + data


def _varint(n):
    """protobuf's base-128 varint of n >= 0."""
    if n < 0x80:
        return bytes((n,))
    out = bytearray()
    while n >= 0x80:
        out.append(n & 0x7F | 0x80)
        n >>= 7
    out.append(n)
    return bytes(out)


def _item_kind(item):
    kind = item.WhichOneof("kind")
    return "%s of world %d" % (kind, getattr(item, kind).world_id)


class StreamSubscriber(_SocketOwner):
    """Subscribes to a server's frame stream (PUB) for one world, or every world when
    world_id is None. next() waits at most timeout_ms and returns None when nothing came.

    ZeroMQ subscriptions take effect asynchronously: frames published right after
    construction may be missed. A CURVE server's stream needs server_public_key and
    client_secret_key as Client takes them; with a refused key nothing arrives.
    """

    def __init__(self, stream_endpoint=DEFAULT_STREAM_ENDPOINT, world_id=None, context=None,
                 server_public_key=None, client_secret_key=None):
        curve = _curve_keys(server_public_key, client_secret_key)
        self.endpoint = stream_endpoint
        self._own_context = context is None
        self._context = zmq.Context() if context is None else context
        self._socket = self._context.socket(zmq.SUB)
        self._socket.setsockopt(zmq.LINGER, 0)
        _apply_curve(self._socket, curve)
        topic = "world/" if world_id is None else "world/%d/" % world_id
        self._socket.setsockopt(zmq.SUBSCRIBE, topic.encode())
        self._socket.connect(stream_endpoint)

    def next(self, timeout_ms):
        """(topic str, pong_pb2.StreamFrame) of the next streamed frame, or None on timeout."""
        if not self._socket.poll(timeout_ms, zmq.POLLIN):
            return None
        parts = self._socket.recv_multipart()
        if len(parts) != 2:
            raise PongError("stream protocol error from %s: %d-part message, expected 2"
                            % (self.endpoint, len(parts)), endpoint=self.endpoint)
        try:
            return parts[0].decode(), pong_pb2.StreamFrame.FromString(parts[1])
        except (DecodeError, UnicodeDecodeError):
            raise PongError("stream protocol error from %s: unparseable message"
                            % self.endpoint, endpoint=self.endpoint) from None

