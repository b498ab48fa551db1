"""What robot plugins share: the paper's Table 1 antigens, Table 2 antibodies and RL scores,
and the sensor readings they are computed from, for any robot.

A robot plugin (the paper's Pioneer, or a smaller robot) registers subclasses of these with its own
names and defaults (a class attribute ``DEFAULTS``, or :func:`~.antibodies.table2_antibodies`
for the sixteen antibodies), and adds its own sensor models where its hardware differs. It
imports them from here, never from another robot plugin.

- :mod:`.sensing`: offset and protocol checks, the reuse-while-still cache.
- :mod:`.laser`: a laser's geometry and 30 degree sectors, the LaserScan reading (Z_min, Z_av,
  R_min, Z_max).
- :mod:`.camera`: the colour-blob camera that sees the door markers.
- :mod:`.odometry`: the odometer reading.
- :mod:`.antigens`: Table 1's antigens and their detector.
- :mod:`.antibodies`: Table 2's sixteen behaviours.
- :mod:`.rules`, :mod:`.reinforcer`: the RL scores (tau of Eq. 14) by the dominant antigen.
- :mod:`.registration`: a robot's components and spec registered in one call.
- :mod:`.fused`, :mod:`.fused_sensing`, :mod:`.fused_build`: the detector, antibodies, RL
  scores and shared readings as the robot functions of a compiled episode
  (:mod:`arbiter_core.fused`), and what building a robot's part from them shares.
"""
