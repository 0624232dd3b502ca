"""The robot's world in PyBullet (DESIGN.md): field, goals, beacons, ball, the ERS-7-like robot, its camera.

Imports only `protocol` of our packages. Modules, one concept each:
- sim.config: SimConfig, the validated settings;
- sim.world: carpet, lines, goals, beacons and the ball;
- sim.robot: the robot built from protocol.robot, its joints, accelerometer and stand posture;
- sim.camera: the head camera (TinyRenderer, YUV, radial colour distortion, noise);
- sim.labels: ground-truth pixel classes and the segmentation-to-label map;
- sim.body: SimBody, the player's Body in lockstep simulated time.
"""
