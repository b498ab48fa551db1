# The paper's I_D and R8 on a second robot, a TurtleBot3 Burger (plugins/arbiter_turtlebot3:
# LDS-01 360-degree laser, 0.22 m/s, 2.84 rad/s, radius 0.105 m, a camera), in M1 scaled to
# its size (M1-small: M1 x 0.42), on the maze simulator and on IR-SIM. Table 1's antigens,
# Table 2's antibodies and the RL scores are the Pioneer's, scaled to the Burger's size and
# speed (docs/assumptions.md, "A second robot: the TurtleBot3 Burger"). Needs the extra
# for IR-SIM: pip install -e '.[irsim]'.
# Run it with:  arbiter run examples/turtlebot3.yaml   (the README's "A second robot" says
# what it gives; the IR-SIM stage is the slow one: about 4 min of CPU per run that times out).
name: turtlebot3
description: I_D and R8 on a TurtleBot3 Burger in M1 scaled to its size, on the maze simulator and on IR-SIM
seed: 2010
robot: turtlebot3
time_limit: 6000                # s: the paper protocol's 1500 s times the Burger's size over its speed
                                # relative to the Pioneer's (0.42 / 0.11 = 3.8), rounded up

systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05}}
  R8: {arbiter: R8}
reference: I_D

stages:
  - name: maze
    world: M1-small
    systems: [I_D, R8]
    runs: {D1: 6, D2: 6}
  - name: irsim
    world: "irsim:M1-small"
    systems: [I_D, R8]
    runs: {D1: 2, D2: 2}

report: {trajectories: 2}
