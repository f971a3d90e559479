<?xml version="1.0"?>
<robot name="${'x' * 11000000}" xmlns:xacro="http://wiki.ros.org/xacro">
  <link name="base_link"/>
</robot>
