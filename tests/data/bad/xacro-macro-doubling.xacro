<?xml version="1.0"?>
<robot name="attack" xmlns:xacro="http://wiki.ros.org/xacro">
  <xacro:macro name="m" params="n">
    <xacro:if value="${n > 0}"><xacro:m n="${n - 1}"/><xacro:m n="${n - 1}"/></xacro:if>
  </xacro:macro>
  <xacro:m n="30"/>
  <link name="base_link"/>
</robot>
