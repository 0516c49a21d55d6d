"""Network sessions: several peers simulating one world, only input on the wire (after GGPO
and GGRS). Knows worlds and input queues, not a sport; imports only engine.ecs of ours.

    protocol   the datagrams: header, handshake, inputs with acknowledgements, hashes, state
    endpoint   a non-blocking UDP socket that reads a bounded number of datagrams a poll
    session    the rollback session: prediction, rollback, time synchronisation, the host's
               relay and decisions (drops, returns, spectators), desync detection
"""
