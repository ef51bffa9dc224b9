# The course's one-link warm-up (docs/course.md §1): a link of mass M hinged at A, its centre of mass
# at distance L, angle θ measured from the horizontal. The hinge axis z0 is horizontal, so
# gravity points along −y of frame 0; the COM lies on x1. Expected: τ = M L² θ̈ + M g L cos θ.
name: pendulum
convention: dh
angles: rad
gravity: [0, -9.81, 0]
parameters: {M: 1.2, L: 0.8}
joints:
  - name: theta
    type: revolute
    theta: 0
    d: 0
    a: 0
    alpha: 0
    link: {name: bar, mass: M, com: [L, 0, 0]}
