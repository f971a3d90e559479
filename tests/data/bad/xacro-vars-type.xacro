<?xml version="1.0"?>
<robot name="attack" xmlns:xacro="http://wiki.ros.org/xacro">
  <material name="${python.vars(python.type)['__subclasses__'](python.object)}"/>
  <link name="base_link"/>
</robot>
