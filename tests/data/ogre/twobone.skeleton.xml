<?xml version="1.0" encoding="UTF-8"?>
<skeleton>
    <!-- A root rotated 90 degrees about y and a child 1 above it rotated 90 degrees
         about z in the binding pose. Clip "move": at t=1 the root is translated by
         (0,0,1) and the child by (0,1,0), both in their parent's frame, and the
         child rotated 90 degrees about x in its own. Written for mimic's tests
         (tests/test_ogre.c); our own work, same licence as mimic. -->
    <bones>
        <bone id="0" name="root">
            <position x="0" y="0" z="0"/>
            <rotation angle="1.5707963267948966"><axis x="0" y="1" z="0"/></rotation>
        </bone>
        <bone id="1" name="child">
            <position x="0" y="1" z="0"/>
            <rotation angle="1.5707963267948966"><axis x="0" y="0" z="1"/></rotation>
        </bone>
    </bones>
    <bonehierarchy>
        <boneparent bone="child" parent="root"/>
    </bonehierarchy>
    <animations>
        <animation name="move" length="1">
            <tracks>
                <track bone="root">
                    <keyframes>
                        <keyframe time="0">
                            <translate x="0" y="0" z="0"/>
                            <rotate angle="0"><axis x="1" y="0" z="0"/></rotate>
                        </keyframe>
                        <keyframe time="1">
                            <translate x="0" y="0" z="1"/>
                            <rotate angle="0"><axis x="1" y="0" z="0"/></rotate>
                        </keyframe>
                    </keyframes>
                </track>
                <track bone="child">
                    <keyframes>
                        <keyframe time="0">
                            <translate x="0" y="0" z="0"/>
                            <rotate angle="0"><axis x="1" y="0" z="0"/></rotate>
                        </keyframe>
                        <keyframe time="1">
                            <translate x="0" y="1" z="0"/>
                            <rotate angle="1.5707963267948966"><axis x="1" y="0" z="0"/></rotate>
                        </keyframe>
                    </keyframes>
                </track>
            </tracks>
        </animation>
    </animations>
</skeleton>
