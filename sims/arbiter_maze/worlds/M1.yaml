# Maze world M1 of Whitbrook, Aickelin and Garibaldi, rebuilt from the paper's text (its
# Figure 1 is missing): six rooms of 7 m x 6 m in sequence, joined by 1.4 m doorways,
# each with a cyan marker square, and three obstacles in each of rooms 1-5. The rooms snake
# through two rows: 1 -> 2 -> 3 along the bottom, up into 4, and 4 -> 5 -> 6 back along
# the top. In rooms 2 to 5 a partition wall hides the way out from the way in, so the
# robot has to search each room for the next marker. Crossing door 5 (into room 6)
# completes the course. Design notes and a picture: docs/assumptions.md; the format:
# docs/worlds.md.
name: M1
description: "the paper's maze M1 (rebuilt): 6 rooms in sequence, 5 doors, 16 obstacles, 21 m x 12 m"
bounds: [0, 0, 21, 12]
boundary: true
start: [1.5, 1.5, 90]          # x, y (m), heading (degrees): room 1, facing north

walls:
  - [[7, 0], [7, 3.9]]          # rooms 1 | 2; door 1 above
  - [[7, 5.3], [7, 10.1]]       # rooms 1 | 2 and 6 | 5; door 5 above
  - [[7, 11.5], [7, 12]]
  - [[14, 0], [14, 0.8]]        # rooms 2 | 3; door 2
  - [[14, 2.2], [14, 6.5]]      # rooms 2 | 3 and 5 | 4; door 4
  - [[14, 7.9], [14, 12]]
  - [[0, 6], [14, 6]]           # bottom row | top row, closed
  - [[14, 6], [18.8, 6]]        # rooms 3 | 4; door 3 at the right
  - [[20.2, 6], [21, 6]]
  # partitions: each hides a room's exit from its entrance
  - [[11, 0], [11, 3.2]]        # room 2
  - [[17, 3.0], [17, 6]]        # room 3
  - [[17, 6], [17, 9]]          # room 4
  - [[10.5, 12], [10.5, 8.5]]   # room 5

obstacles:
  # room 1 (start)
  - {center: [3.5, 3.0], size: [1.0, 1.0]}
  - {center: [5.4, 1.3], size: [0.8, 0.8], angle: 20}
  - {center: [1.8, 4.6], size: [1.2, 0.6]}
  # room 2
  - {center: [9.0, 2.0], size: [1.0, 0.8], angle: 30}
  - {center: [10.0, 5.0], size: [0.6, 0.6]}
  - {center: [12.6, 4.6], size: [0.8, 0.8]}
  # room 3
  - {center: [15.5, 3.8], size: [0.8, 0.8], angle: 15}
  - {center: [18.5, 1.6], size: [1.0, 1.0], angle: 45}
  - {center: [20.0, 3.5], size: [0.6, 1.0]}
  # room 4
  - {center: [19.5, 9.5], size: [1.0, 1.0]}
  - {center: [15.5, 10.5], size: [0.8, 0.8], angle: 30}
  - {center: [20.0, 11.2], size: [0.8, 0.6]}
  # room 5
  - {center: [12.2, 9.8], size: [1.0, 0.8]}
  - {center: [8.8, 7.4], size: [0.8, 0.8], angle: 30}
  - {center: [9.0, 9.6], size: [0.6, 0.6]}
  # room 6 (the goal)
  - {center: [3.0, 9.5], size: [1.0, 1.0]}

doors:
  - line: [[7, 3.9], [7, 5.3]]           # 1: room 1 -> 2
    marker: {size: 0.5}
  - line: [[14, 0.8], [14, 2.2]]         # 2: room 2 -> 3
    marker: {size: 0.5}
  - line: [[18.8, 6], [20.2, 6]]         # 3: room 3 -> 4
    marker: {size: 0.5}
  - line: [[14, 6.5], [14, 7.9]]         # 4: room 4 -> 5
    marker: {size: 0.5}
  - line: [[7, 10.1], [7, 11.5]]         # 5: room 5 -> 6
    marker: {size: 0.5}
