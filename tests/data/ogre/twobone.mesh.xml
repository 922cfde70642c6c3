<?xml version="1.0" encoding="UTF-8"?>
<mesh>
    <!-- Two tetrahedra, one skinned to each bone of twobone.skeleton.xml. Written
         for mimic's tests (tests/test_ogre.c); our own work, same licence as mimic. -->
    <submeshes>
        <submesh material="none" usesharedvertices="false" use32bitindexes="false" operationtype="triangle_list">
            <faces count="8">
                <face v1="0" v2="2" v3="1"/>
                <face v1="0" v2="1" v3="3"/>
                <face v1="0" v2="3" v3="2"/>
                <face v1="1" v2="2" v3="3"/>
                <face v1="4" v2="6" v3="5"/>
                <face v1="4" v2="5" v3="7"/>
                <face v1="4" v2="7" v3="6"/>
                <face v1="5" v2="6" v3="7"/>
            </faces>
            <geometry vertexcount="8">
                <vertexbuffer positions="true" normals="false">
                    <vertex><position x="0" y="0" z="0"/></vertex>
                    <vertex><position x="0.5" y="0" z="0"/></vertex>
                    <vertex><position x="0" y="0" z="0.5"/></vertex>
                    <vertex><position x="0" y="-0.5" z="0"/></vertex>
                    <vertex><position x="0" y="1" z="0"/></vertex>
                    <vertex><position x="0" y="2" z="0"/></vertex>
                    <vertex><position x="0" y="1" z="1"/></vertex>
                    <vertex><position x="1" y="1" z="0"/></vertex>
                </vertexbuffer>
            </geometry>
            <boneassignments>
                <vertexboneassignment vertexindex="0" boneindex="0" weight="1"/>
                <vertexboneassignment vertexindex="1" boneindex="0" weight="1"/>
                <vertexboneassignment vertexindex="2" boneindex="0" weight="1"/>
                <vertexboneassignment vertexindex="3" boneindex="0" weight="1"/>
                <vertexboneassignment vertexindex="4" boneindex="1" weight="1"/>
                <vertexboneassignment vertexindex="5" boneindex="1" weight="1"/>
                <vertexboneassignment vertexindex="6" boneindex="1" weight="1"/>
                <vertexboneassignment vertexindex="7" boneindex="1" weight="1"/>
            </boneassignments>
        </submesh>
    </submeshes>
    <skeletonlink name="twobone.skeleton"/>
</mesh>
