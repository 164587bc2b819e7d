"""EnvBase: what PongEnv and PongVectorEnv share: their worlds on one connection (a
WorldGroup), the observation type, the last frame of each ROW_DELTA world (a FrameCache), and
client, close(), the context manager and repr()."""

from pong.v1 import pong_pb2

from .errors import PongError
from .frame_cache import FrameCache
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
        # ROW_DELTA frames are the rows changed since the world's previous frame: each world's
        # is held here, and every batch of frames is taken onto them (_decode).
        self._frames = FrameCache(self._worlds.world_ids, self._worlds.height,
                                  self._worlds.width, packed=self._obs_type.packed) \
            if encoding == pong_pb2.FRAME_ENCODING_ROW_DELTA else None

    def _run(self, request, *args):
        """request(*args), a call of the connection's; with ROW_DELTA worlds, its PongError
        forgets every world's frame (what the request brought is unknown) and is raised saying
        so."""
        try:
            return request(*args)
        except PongError as error:
            if self._frames is None:
                raise
            raise self._frames.lost(error) from None

    def _decode(self, batch, out=None):
        """The observations of an ObservationBatch of every world's frame, in order (into
        `out` as ObsType.decode_batch): with ROW_DELTA worlds, the frames are taken onto
        theirs first (FrameCache.take; FrameError when one does not apply)."""
        if self._frames is None:
            return self._obs_type.decode_batch(batch, out)
        self._frames.take(batch)
        return self._frames.decode(self._obs_type, batch, out)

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
