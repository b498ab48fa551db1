# Maze world M1 scaled by 0.42 for a robot of radius 0.105 m (a TurtleBot3 Burger; the Pioneer
# of M1 has 0.25 m, and 0.105 / 0.25 = 0.42): every length of M1.yaml times 0.42, the angles and
# the topology unchanged (six rooms in sequence, five doors, sixteen obstacles), so that the robot
# meets the maze as the Pioneer meets M1. Its laser (3.5 m) sees about as far, in room lengths,
# as the Pioneer's (8 m x 0.42 = 3.36 m). Made from M1.yaml by scaling; docs/assumptions.md says why.
name: M1-small
description: "M1 scaled by 0.42 (for a 0.105 m robot): 6 rooms, 5 doors, 16 obstacles, 8.82 m x 5.04 m"
bounds: [0, 0, 8.82, 5.04]
boundary: true
start: [0.63, 0.63, 90]      # x, y (m), heading (degrees): room 1, facing north

walls:
  - [[2.94, 0], [2.94, 1.638]]
  - [[2.94, 2.226], [2.94, 4.242]]
  - [[2.94, 4.83], [2.94, 5.04]]
  - [[5.88, 0], [5.88, 0.336]]
  - [[5.88, 0.924], [5.88, 2.73]]
  - [[5.88, 3.318], [5.88, 5.04]]
  - [[0, 2.52], [5.88, 2.52]]
  - [[5.88, 2.52], [7.896, 2.52]]
  - [[8.484, 2.52], [8.82, 2.52]]
  - [[4.62, 0], [4.62, 1.344]]
  - [[7.14, 1.26], [7.14, 2.52]]
  - [[7.14, 2.52], [7.14, 3.78]]
  - [[4.41, 5.04], [4.41, 3.57]]

obstacles:
  - {center: [1.47, 1.26], size: [0.42, 0.42]}
  - {center: [2.268, 0.546], size: [0.336, 0.336], angle: 20}
  - {center: [0.756, 1.932], size: [0.504, 0.252]}
  - {center: [3.78, 0.84], size: [0.42, 0.336], angle: 30}
  - {center: [4.2, 2.1], size: [0.252, 0.252]}
  - {center: [5.292, 1.932], size: [0.336, 0.336]}
  - {center: [6.51, 1.596], size: [0.336, 0.336], angle: 15}
  - {center: [7.77, 0.672], size: [0.42, 0.42], angle: 45}
  - {center: [8.4, 1.47], size: [0.252, 0.42]}
  - {center: [8.19, 3.99], size: [0.42, 0.42]}
  - {center: [6.51, 4.41], size: [0.336, 0.336], angle: 30}
  - {center: [8.4, 4.704], size: [0.336, 0.252]}
  - {center: [5.124, 4.116], size: [0.42, 0.336]}
  - {center: [3.696, 3.108], size: [0.336, 0.336], angle: 30}
  - {center: [3.78, 4.032], size: [0.252, 0.252]}
  - {center: [1.26, 3.99], size: [0.42, 0.42]}

doors:
  - line: [[2.94, 1.638], [2.94, 2.226]]
    marker: {size: 0.21}
  - line: [[5.88, 0.336], [5.88, 0.924]]
    marker: {size: 0.21}
  - line: [[7.896, 2.52], [8.484, 2.52]]
    marker: {size: 0.21}
  - line: [[5.88, 2.73], [5.88, 3.318]]
    marker: {size: 0.21}
  - line: [[2.94, 4.242], [2.94, 4.83]]
    marker: {size: 0.21}
