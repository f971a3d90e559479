<?xml version="1.0"?>
<robot name="attack" xmlns:xacro="http://wiki.ros.org/xacro">
  <xacro:property name="p" value="open('stiffmap-xacro-marker', 'w').write('x')"/>
  <material name="$(eval ${p})"/>
  <link name="base_link"/>
</robot>
