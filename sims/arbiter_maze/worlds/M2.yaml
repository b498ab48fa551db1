# Maze world M2 of Whitbrook, Aickelin and Garibaldi, rebuilt from the paper's text (its
# Figure 2 is missing): "more rooms with more obstacles and generally less space for the
# robot to move around in" than M1. Eight rooms of 5.5 m x 5 m in sequence, joined by
# 1.2 m doorways with cyan marker squares: 1 -> 4 along the bottom, up into 5, and
# 5 -> 8 back along the top. In rooms 2 to 7 a partition wall hides the way out from the
# way in and leaves a 2 m passage round its end; 25 obstacles. Crossing door 7 (into
# room 8) completes the course. Design notes and a picture: docs/assumptions.md; the
# format: docs/worlds.md.
name: M2
description: "the paper's maze M2 (rebuilt): 8 rooms in sequence, 7 doors, 25 obstacles, 22 m x 10 m"
bounds: [0, 0, 22, 10]
boundary: true
start: [1.0, 1.0, 90]          # x, y (m), heading (degrees): room 1, facing north

walls:
  - [[5.5, 0], [5.5, 3.4]]      # rooms 1 | 2; door 1 above
  - [[5.5, 4.6], [5.5, 8.4]]    # rooms 1 | 2 and 8 | 7; door 7 above
  - [[5.5, 9.6], [5.5, 10]]
  - [[11, 0], [11, 0.4]]        # rooms 2 | 3; door 2
  - [[11, 1.6], [11, 5.4]]      # rooms 2 | 3 and 7 | 6; door 6
  - [[11, 6.6], [11, 10]]
  - [[16.5, 0], [16.5, 3.4]]    # rooms 3 | 4; door 3 above
  - [[16.5, 4.6], [16.5, 8.4]]  # rooms 3 | 4 and 6 | 5; door 5 above
  - [[16.5, 9.6], [16.5, 10]]
  - [[0, 5], [20.2, 5]]         # bottom row | top row; rooms 4 | 5 meet at door 4
  - [[21.4, 5], [22, 5]]
  # partitions: each hides a room's exit from its entrance
  - [[8.5, 0], [8.5, 3.0]]      # room 2
  - [[14, 5], [14, 2.0]]        # room 3
  - [[19.2, 5], [19.2, 2.5]]    # room 4
  - [[19, 5], [19, 7.5]]        # room 5
  - [[13.75, 10], [13.75, 7.0]] # room 6
  - [[8.25, 5], [8.25, 8.0]]    # room 7

obstacles:
  # room 1 (start)
  - {center: [2.6, 2.2], size: [1.0, 0.8], angle: 25}
  - {center: [4.3, 1.0], size: [0.7, 0.7]}
  - {center: [1.3, 3.8], size: [0.8, 0.8]}
  - {center: [3.6, 4.2], size: [0.6, 0.6]}
  # room 2
  - {center: [6.8, 1.5], size: [0.8, 0.8], angle: 20}
  - {center: [7.0, 4.5], size: [0.5, 0.5]}
  - {center: [9.8, 3.9], size: [0.6, 0.6]}
  - {center: [10.2, 2.2], size: [0.5, 0.5]}
  # room 3
  - {center: [12.4, 3.5], size: [0.8, 0.8], angle: 15}
  - {center: [12.6, 1.9], size: [0.5, 0.5]}
  - {center: [15.5, 1.2], size: [0.7, 0.7]}
  - {center: [15.6, 3.0], size: [0.5, 0.5]}
  # room 4
  - {center: [17.8, 2.0], size: [0.7, 0.7], angle: 30}
  - {center: [20.5, 1.2], size: [0.8, 0.8]}
  - {center: [21.3, 3.2], size: [0.5, 0.5]}
  # room 5
  - {center: [21.2, 8.6], size: [0.6, 0.6]}
  - {center: [17.6, 6.4], size: [0.8, 0.8], angle: 20}
  - {center: [19.6, 9.3], size: [0.5, 0.5]}
  # room 6
  - {center: [15.3, 7.6], size: [0.7, 0.7], angle: 25}
  - {center: [12.3, 8.6], size: [0.8, 0.8]}
  - {center: [14.6, 5.6], size: [0.5, 0.5]}
  # room 7
  - {center: [9.7, 7.0], size: [0.7, 0.7], angle: 40}
  - {center: [6.8, 6.5], size: [0.8, 0.8]}
  - {center: [9.5, 9.4], size: [0.5, 0.5]}
  # room 8 (the goal)
  - {center: [2.5, 7.5], size: [1.0, 1.0]}

doors:
  - line: [[5.5, 3.4], [5.5, 4.6]]       # 1: room 1 -> 2
    marker: {size: 0.5}
  - line: [[11, 0.4], [11, 1.6]]         # 2: room 2 -> 3
    marker: {size: 0.5}
  - line: [[16.5, 3.4], [16.5, 4.6]]     # 3: room 3 -> 4
    marker: {size: 0.5}
  - line: [[20.2, 5], [21.4, 5]]         # 4: room 4 -> 5
    marker: {size: 0.5}
  - line: [[16.5, 8.4], [16.5, 9.6]]     # 5: room 5 -> 6
    marker: {size: 0.5}
  - line: [[11, 5.4], [11, 6.6]]         # 6: room 6 -> 7
    marker: {size: 0.5}
  - line: [[5.5, 8.4], [5.5, 9.6]]       # 7: room 7 -> 8
    marker: {size: 0.5}
