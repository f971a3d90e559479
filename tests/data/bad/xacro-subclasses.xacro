<?xml version="1.0"?>
<robot name="attack" xmlns:xacro="http://wiki.ros.org/xacro">
  <material name="${[c for c in python.vars(python.type)['__subclasses__'](python.object) if 'Popen' in str(c)][0](['touch', 'stiffmap-xacro-marker'])}"/>
  <link name="base_link"/>
</robot>
