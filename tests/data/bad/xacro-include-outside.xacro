<?xml version="1.0"?>
<robot name="attack" xmlns:xacro="http://wiki.ros.org/xacro">
  <xacro:include filename="/etc/hostname"/>
  <link name="base_link"/>
</robot>
