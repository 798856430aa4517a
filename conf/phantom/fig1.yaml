defaults:
  - /schema/phantom/phantom@_here_

name: fig1
