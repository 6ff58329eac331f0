%YAML:1.0
---
# NOMINAL intrinsics of a Logitech C920 at 640 x 480 (about 78 degrees diagonal, no distortion),
# the same pinhole the twin renders with. Not a calibration: calibrate your own camera with
# OpenCV and point camera.calibration at the file it writes (docs/lab-guide.md).
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 494., 0., 319.5, 0., 494., 239.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
