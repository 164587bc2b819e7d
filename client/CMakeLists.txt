# client library: written next (pong::client)
