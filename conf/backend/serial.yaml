# A real 2-DOF robot over a serial port, observed by a fixed camera (docs/robot.md).
# Give the port, the camera and the calibration folder, e.g. for the emulator:
#   vasctk robot emulate emulator.endpoint=outputs/emu/endpoint.json   (prints port, camera)
#   vasctk robot calibrate calibrate.endpoint=outputs/emu/endpoint.json out=outputs/emu/cal
#   vasctk eval backend=serial backend.port=/dev/pts/N backend.camera=http://... \
#     backend.calibration=outputs/emu/cal policy=forward
defaults:
  - /schema/backend/serial@_here_

name: serial
