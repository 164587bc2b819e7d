#!/usr/bin/env python3
"""Reading a Batch reply into an ObservationBatch: the compiled reader against pong_pb2.

Steps K worlds of a server a few times in each frame encoding, serializes the last Batch
reply, then times, interleaved in one process, ObservationBatch.from_reply (one C call,
native/batch_reply.h) and what pong_client does without the library (Response.FromString, a
Python step per item, ObservationBatch.from_observations). Prints the minimum of --calls
calls of each, in us per world, and the ratio.

    /usr/bin/python3 client/python/bench/reply_read.py --build build [--k 16,64]
"""

import argparse
import timeit

from side_by_side import add_arguments, bench_server, load


def reply(endpoint, k, encoding, seed):
    """The bytes of a Response to a Batch stepping K worlds after a few steps: the server's
    results, serialized again by protobuf as the server serializes them."""
    import numpy as np
    import pong_client
    from pong.v1 import pong_pb2

    with pong_client.Client(endpoint) as client:
        worlds = [client.create_world(seed=seed + i, encoding=encoding).world_id
                  for i in range(k)]
        client.run_batch([pong_client.reset_item(world) for world in worlds])
        for actions in np.random.default_rng(seed).integers(1, 4, size=(25, k)):
            results = client.run_batch([pong_client.step_item(world, int(action))
                                        for world, action in zip(worlds, actions)])
        response = pong_pb2.Response(request_id=2 ** 20)
        for result in results:
            response.batch.results.add().observation.CopyFrom(result)
        client.close_worlds(worlds)
        return response.SerializeToString(), response.request_id


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(parser)
    parser.add_argument("--k", default="16,64", help="worlds per reply, comma-separated")
    parser.add_argument("--calls", type=int, default=300, help="timed calls of each reader")
    args = parser.parse_args()

    rows = []
    with bench_server(args) as endpoint:
        from pong.v1 import pong_pb2
        from pong_client import _native
        from pong_client.observation_batch import ObservationBatch

        if _native.library is None:
            parser.error("the compiled library did not load: %s" % _native.reason)

        def parsed(data):
            results = pong_pb2.Response.FromString(data).batch.results
            return ObservationBatch.from_observations(
                [r.observation for r in results if r.WhichOneof("result") == "observation"])

        for name, encoding in (("packed", pong_pb2.FRAME_ENCODING_PACKED_BITS),
                               ("row_runs", pong_pb2.FRAME_ENCODING_ROW_RUNS)):
            for k in (int(k) for k in args.k.split(",")):
                data, request_id = reply(endpoint, k, encoding, args.seed)
                compiled, protobuf = [], []
                for _ in range(args.calls):
                    compiled.append(timeit.timeit(
                        lambda: ObservationBatch.from_reply(data, request_id, k), number=1))
                    protobuf.append(timeit.timeit(lambda: parsed(data), number=1))
                rows.append((name, k, len(data), 1e6 * min(compiled) / k,
                             1e6 * min(protobuf) / k))
    print("reading one Batch reply, minimum of %d calls each, us per world; %s"
          % (args.calls, load()))
    print("%-9s %4s %9s %9s %9s %7s" % ("encoding", "K", "bytes", "compiled", "pong_pb2",
                                        "ratio"))
    for name, k, size, compiled, protobuf in rows:
        print("%-9s %4d %9d %9.2f %9.2f %7.1f" % (name, k, size, compiled, protobuf,
                                                 protobuf / compiled))


if __name__ == "__main__":
    main()
