"""EnvBase: what PongEnv and PongVectorEnv share: their worlds on one connection (a
WorldGroup), the observation type, and client, close(), the context manager and repr()."""

from .obs_type import ObsType, check_obs_type
from .world_group import WorldGroup


class EnvBase:
    """Opens an environment's worlds (_open) and closes them (close); see PongEnv."""

    def _open(self, seeds, endpoint, timeout_ms, client, config, encoding, obs_type):
        """Creates one world per seed (every one with `config` and `encoding`) on `client`,
        or on a connection to `endpoint` opened here, and the observation type `obs_type`
        of their frames. Raises ValueError for an unknown obs_type before connecting."""
        check_obs_type(obs_type)
        name = type(self).__name__
        self._worlds = WorldGroup(seeds, endpoint, timeout_ms, "pong_client." + name, client,
                                  config, encoding, name)
        self._obs_type = ObsType(obs_type, self._worlds.height, self._worlds.width)

    @property
    def client(self):
        """The underlying pong_client.Client, or None after close()."""
        return self._worlds.client

    @property
    def unwrapped(self):
        return self

    def close(self, **kwargs):
        """Closes the worlds and, if owned, the connection. Idempotent. A server that is
        already gone is not an error here."""
        self._worlds.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        client = self._worlds.client
        return "%s(%s, endpoint=%s)" % (type(self).__name__, self._describe(),
                                        client.endpoint if client else "closed")

    def _describe(self):
        """What repr() shows before the endpoint."""
        raise NotImplementedError
