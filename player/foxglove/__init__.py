"""Foxglove, the robotics viewer: our messages as its well-known schemas, and the player's live server.

conversions.py   the player's messages -> Foxglove messages (camera, annotations, transforms, joints, poses, log,
                 numbers as JSON)
converter.py     the conversions by message type, and the Foxglove channels they write to
live_server.py   `cerberus-player --foxglove-port N`: the streams over Foxglove's WebSocket protocol

Why here: the conversions need the player's camera model, kinematics, monitor colours and display conversions
(player.vision, player.motion), and the player may import only protocol, so they are the player's, and the
station's exporter (station/foxglove/export.py) imports them. What needs protocol's facts alone, the field, the
robots and ball, and the truth's scenes, is protocol/foxglove_scene.py (no player module may name the truth: the
composition root hands the truth's conversion to the live server, as it hands the truth to the dock);
protocol/foxglove_conversion.py says what a conversion is and keeps a message whole as JSON.
"""
