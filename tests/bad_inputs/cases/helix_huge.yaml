model: ../../../models/scene.xml
curve:
  type: helix
  radius: 100000
  turns: 1000
