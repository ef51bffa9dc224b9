# The worked example of the course (docs/course.md §4): a fixed vertical post, joint 1 revolute about
# the vertical axis, joint 2 prismatic; point masses m1 at distance L1 along z1, m2 at the origin
# of frame 2. Expected: M = [[m1 L1² + m2 d2², 0], [0, m2]], C = [2 m2 d2 θ̇1 ḋ2, −m2 d2 θ̇1²], G = 0.
name: course-rp
convention: dh
angles: deg
gravity: [0, 0, -9.81]
parameters: {m1: 2.0, L1: 0.5, m2: 1.5}
joints:
  - name: theta1
    type: revolute
    theta: 0
    d: 0
    a: 0
    alpha: -90
    limits: [-180, 180]
    link: {name: link1, mass: m1, com: [0, 0, L1]}
  - name: d2
    type: prismatic
    theta: 0
    d: 0
    a: 0
    alpha: 0
    limits: [0.1, 1.0]
    link: {name: link2, mass: m2, com: [0, 0, 0]}
