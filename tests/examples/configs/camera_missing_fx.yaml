# A camera section without fx: lvi_run must refuse it (status 2, "camera.intrinsics.fx: missing").
name: broken camera calibration
modules:
  vision: true
camera:
  intrinsics:
    width: 320
    height: 240
    fy: 192.0
    cx: 160.2
    cy: 119.1
