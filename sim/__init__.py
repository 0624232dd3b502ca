"""The robot's world in PyBullet (DESIGN.md): field, goals, beacons, ball, the ERS-7-like robot, its camera.

Imports only `protocol` of our packages. Modules, one concept each:
- sim.config: SimConfig, the validated settings;
- sim.world: carpet, lines, goals, beacons and the ball;
- sim.robot: the robot built from protocol.robot, its joints, accelerometer and stand posture;
- sim.camera: the head camera (TinyRenderer, YUV, radial colour distortion, noise);
- sim.labels: ground-truth pixel classes and the segmentation-to-label map;
- sim.body: SimBody, the player's Body in lockstep simulated time;
- sim.robot_driver: one robot's part of lockstep time (targets queue, held target, accelerometer, camera),
  shared by SimBody and the Arena;
- sim.lockstep: the world's clock (camera frames, 8 ms motion frames) and what SimBody and the Arena share;
- sim.arena: many robots in one world (placement, uniforms, the truth of all: WorldTruth);
- sim.render_pool: cameras rendered in worker processes mirroring the world's poses;
- sim.percept_model: the sensor model standing in for vision (percepts from a robot's true pose).
"""
