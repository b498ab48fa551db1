# M1 mirrored left to right (the generalisation maze): every wall, obstacle, door and the start
# of M1 (sims/arbiter_maze/worlds/M1.yaml) reflected in the line x = 10.5, x -> 21 - x, angles
# negated. The same rooms, doors and obstacles in the same order, so the course is as long
# and as hard as M1's, but every turn the robot takes in M1 is the other way here: a reading
# (or a learned table) that favours one side is tested on the other. Never used to choose
# a reading (docs/assumptions.md, "The mazes M1 and M2").
name: M1-mirror
description: "M1 mirrored left to right: 6 rooms in sequence, 5 doors, 16 obstacles, 21 m x 12 m"
bounds: [0, 0, 21, 12]
boundary: true
start: [19.5, 1.5, 90]   # room 1, facing north

walls:
  - [[14, 0], [14, 3.9]]
  - [[14, 5.3], [14, 10.1]]
  - [[14, 11.5], [14, 12]]
  - [[7, 0], [7, 0.8]]
  - [[7, 2.2], [7, 6.5]]
  - [[7, 7.9], [7, 12]]
  - [[21, 6], [7, 6]]
  - [[7, 6], [2.2, 6]]
  - [[0.8, 6], [0, 6]]
  - [[10, 0], [10, 3.2]]
  - [[4, 3], [4, 6]]
  - [[4, 6], [4, 9]]
  - [[10.5, 12], [10.5, 8.5]]

obstacles:
  - {center: [17.5, 3], size: [1, 1]}
  - {center: [15.6, 1.3], size: [0.8, 0.8], angle: -20}
  - {center: [19.2, 4.6], size: [1.2, 0.6]}
  - {center: [12, 2], size: [1, 0.8], angle: -30}
  - {center: [11, 5], size: [0.6, 0.6]}
  - {center: [8.4, 4.6], size: [0.8, 0.8]}
  - {center: [5.5, 3.8], size: [0.8, 0.8], angle: -15}
  - {center: [2.5, 1.6], size: [1, 1], angle: -45}
  - {center: [1, 3.5], size: [0.6, 1]}
  - {center: [1.5, 9.5], size: [1, 1]}
  - {center: [5.5, 10.5], size: [0.8, 0.8], angle: -30}
  - {center: [1, 11.2], size: [0.8, 0.6]}
  - {center: [8.8, 9.8], size: [1, 0.8]}
  - {center: [12.2, 7.4], size: [0.8, 0.8], angle: -30}
  - {center: [12, 9.6], size: [0.6, 0.6]}
  - {center: [18, 9.5], size: [1, 1]}

doors:
  - line: [[14, 3.9], [14, 5.3]]
    marker: {size: 0.5}
  - line: [[7, 0.8], [7, 2.2]]
    marker: {size: 0.5}
  - line: [[2.2, 6], [0.8, 6]]
    marker: {size: 0.5}
  - line: [[7, 6.5], [7, 7.9]]
    marker: {size: 0.5}
  - line: [[14, 10.1], [14, 11.5]]
    marker: {size: 0.5}
