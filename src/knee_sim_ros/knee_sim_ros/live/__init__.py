"""Live view: the graph's topics served to Foxglove over its WebSocket protocol while a run goes.

`server` holds the WebSocket server (foxglove-sdk's, on its own threads), `tf` the TF tree the 3D
panel places the surfaces with, `graph` the wiring into `knee-sim run --live`, `bridge` the
standalone node for a graph started with `ros2 run`.
"""
