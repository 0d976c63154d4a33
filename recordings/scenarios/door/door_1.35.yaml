image: door_1.35.png
resolution: 0.01
origin:
- -1.5
- -2.0
- 0.0
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
