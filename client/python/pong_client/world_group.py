"""WorldGroup: the lock-step worlds an environment creates on one connection (PongEnv one,
PongVectorEnv many), and the connection itself when the environment opened it."""

from .client import Client
from .errors import PongError


class WorldGroup:
    """Worlds created on construction, one per seed, closed by close().

    Args:
        seeds: one world per seed, in order.
        endpoint, timeout_ms, client_name: the connection to open when `client` is None.
        client: a pong_client.Client to use instead (not closed by close()).
        config: None, a pong_pb2.WorldConfig or a dict of overrides, for every world.
        encoding: the wire frame encoding of every world.
        owner: the environment's name, for the error of a call after close().

    Attributes: specs (each world's pong_pb2.WorldSpec), world_ids, seeds (each world's
    CreateWorld seed), height and width (world 0's frame size).
    """

    def __init__(self, seeds, endpoint, timeout_ms, client_name, client, config, encoding,
                 owner):
        self._owner = owner
        self._own_client = client is None
        self._client = Client(endpoint, timeout_ms=timeout_ms, client_name=client_name) \
            if client is None else client
        self.specs = []
        self.world_ids = []
        self.seeds = [int(seed) for seed in seeds]
        try:
            for seed in seeds:
                spec = self._client.create_world(config=config, seed=seed, encoding=encoding)
                self.specs.append(spec)
                self.world_ids.append(spec.world_id)
        except BaseException:
            self.close()
            raise
        self.height, self.width = self.specs[0].height, self.specs[0].width

    @property
    def client(self):
        """The connection, or None after close()."""
        return self._client

    def live(self):
        """The connection; PongError when the group is closed."""
        if self._client is None:
            raise PongError("%s is closed" % self._owner)
        return self._client

    @property
    def closed(self):
        return self._client is None

    def close(self):
        """Closes the worlds and, if owned, the connection. Idempotent. A server that is
        already gone is not an error here."""
        if self._client is None:
            return
        if self.world_ids and not self._client.closed:
            try:
                self._client.close_worlds(self.world_ids)
            except PongError:
                pass
        if self._own_client:
            self._client.close()
        self._client = None
