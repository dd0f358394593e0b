model: ../../../models/scene.xml
curve: [unclosed
