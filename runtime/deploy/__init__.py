"""One process per robot: the wire encoding (:mod:`~runtime.deploy.wire`), transports
(:mod:`~runtime.deploy.transport`), the robot and world processes
(:mod:`~runtime.deploy.node`) and the merged team trace (:mod:`~runtime.deploy.merge`).
See docs/deploy.md."""
