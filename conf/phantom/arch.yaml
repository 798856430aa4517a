defaults:
  - /schema/phantom/phantom@_here_

# an aortic-arch-like plate: a trunk over an arch into a closed root, three side branches
# off the arch's outer curve (phantom.target=0|1|2 picks the branch). The standard wire
# reaches all three (docs/physics.md, "An aortic-arch-like plate")
name: arch
