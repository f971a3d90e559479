<?xml version="1.0"?>
<robot name="attack" xmlns:xacro="http://wiki.ros.org/xacro">
  <xacro:macro name="m"><xacro:m/></xacro:macro>
  <xacro:m/>
  <link name="base_link"/>
</robot>
