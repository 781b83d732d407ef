<mujocoinclude model="MyoArm_v0.01">
<!-- =================================================
    Copyright 2025 Vikash Kumar, Vittorio Caggiano
    Model	:: MyoArm (MuJoCoV2.0)
    Author	:: Vikash Kumar (vikashplus@gmail.com), Vittorio Caggiano
    source	:: https://github.com/vikashplus
    License	:: Under Apache License, Version 2.0 (the "License"); you may not use this file except in compliance with the License. You may obtain a copy of the License at http://www.apache.org/licenses/LICENSE-2.0 Unless required by applicable law or agreed to in writing, software distributed under the License is distributed on an "AS IS" BASIS, WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied. See the License for the specific language governing permissions and limitations under the License.
====================================================== -->

    <compiler inertiafromgeom="auto" angle="radian" balanceinertia="true" boundmass="0.001" boundinertia=".0001" meshdir=".." texturedir=".."/>
    <size njmax="1000" nconmax="400" nuser_jnt="1"/>
    <option timestep="0.002"/>

    <visual>
        <headlight diffuse="1 1 1"/>
        <scale actuatorwidth=".075"/>
    </visual>

    <default class="main">
        <geom contype="0" conaffinity="0"/>
        <tendon rgba="0.95 0.3 0.3 41" width="0.001"/>
        <default class="arm">
            <joint limited="true" damping="1.05" armature="1e-4" stiffness="0"/>
            <geom margin="0.001" rgba="0.8 0.8 0.8 1" contype="0" conaffinity="0"/>
            <site size="0.0025" group="2"/>
            <tendon rgba="0.95 0.3 0.3 41" width="0.003"/>
            <default class="muscle">
                <general biasprm="0.75 1.05 -1 200 0.5 1.6 1.5 1.3 1.2 0" biastype="muscle" ctrllimited="true" ctrlrange="0 1" dynprm="0.01 0.04 0 0 0 0 0 0 0 0" dyntype="muscle" gainprm="0.75 1.05 -1 200 0.5 1.6 1.5 1.3 1.2 0" gaintype="muscle"/>
            </default>
            <default class="myohand_coll">
                <geom type="capsule" group="4" contype="1" conaffinity="0" condim="3" rgba="0.8 0.7 .5 .1" margin="0.001" material="MatSkin"/>
            </default>
            <default class="myoarm_coll">
                <geom type="capsule" group="4" contype="1" conaffinity="0" condim="3" rgba="0.8 0.7 .5 .1" margin="0.001" material="MatSkin"/>
            </default>
            <default class="wrap">
                <geom group="3" rgba="0.19 0.83 0.78 0.2"/>
            </default>
            <default class="marker">
                 <site rgba="1 0.1 0.5 0.5" size="0.001" group="4"/>
            </default>
        </default>
        <default class="upperarm_muscle">
            <general biasprm="0.75 1.05 -1 200 0.5 1.6 1.5 1.3 1.2 0" biastype="muscle" ctrllimited="true" ctrlrange="0 1" dynprm="0.01 0.04 0 0 0 0 0 0 0 0" dyntype="muscle" gainprm="0.75 1.05 -1 200 0.5 1.6 1.5 1.3 1.2 0" gaintype="muscle"/>
            <tendon rgba="0.95 0.3 0.3 41" width="0.007"/>
        </default>
        <default class="forearm_muscle">
            <muscle ctrllimited="true" ctrlrange="0 1" />
            <tendon rgba="0.95 0.3 0.3 41" width="0.002"/>
        </default>
        <default class="elbow">
            <joint limited="true" damping="0.75" armature="1e-4" stiffness="0"/>
            <geom margin="0.001" rgba="0.8 0.8 0.8 1" contype="0" conaffinity="0"/>
            <site size="0.0025" group="2"/>
            <tendon rgba="0.95 0.3 0.3 41" width="0.002"/>
        </default>
        <default class="wrist">
            <joint limited="true" damping=".05" armature="1e-4" stiffness="0"/>
            <geom margin="0.001" rgba="0.8 0.8 0.8 1" contype="0" conaffinity="0"/>
            <site size="0.0025" group="2"/>
            <tendon rgba="0.95 0.3 0.3 41" width="0.002"/>
        </default>
        <default class="fingers">
            <joint limited="true" damping=".05" armature="1e-4" stiffness="0"/>
            <geom margin="0.001" rgba="0.8 0.8 0.8 1" contype="0" conaffinity="0"/>
            <site size="0.0025" group="2"/>
        </default>

    </default>

    <asset>
        <mesh file="../myo_sim/meshes/thorax.stl" name="ground_geom_1_thorax"/>
        <mesh file="../myo_sim/meshes/clavicle.stl" name="clavicle_geom_1_clavicle"/>
        <mesh file="../myo_sim/meshes/scapula.stl" name="scapula_geom_1_scapula"/>
        <mesh file="../myo_sim/meshes/humerus.stl" name="humerus_geom_1_humerus"/>
        <mesh file="../myo_sim/meshes/ulna.stl" name="ulna_geom_1_ulna"/>
        <mesh file="../myo_sim/meshes/radius.stl" name="radius_geom_1_radius"/>
        <mesh file="../myo_sim/meshes/lunate.stl" name="proximal_row_geom_1_lunate"/>
        <mesh file="../myo_sim/meshes/scaphoid.stl" name="proximal_row_geom_2_sdfastSCAPHOIDw"/>
        <mesh file="../myo_sim/meshes/pisiform.stl" name="proximal_row_geom_3_sdfastPISIFORMw"/>
        <mesh file="../myo_sim/meshes/triquetrum.stl" name="proximal_row_geom_4_sdfastTRIQUETRALw"/>

        <mesh name="thorax" file="../myo_sim/meshes/thorax.stl" scale="1 1 1"/>
        <mesh name="clavicle" file="../myo_sim/meshes/clavicle.stl" scale="1 1 1"/>
        <mesh name="scapula" file="../myo_sim/meshes/scapula.stl" scale="1 1 1"/>
        <mesh name="humerus" file="../myo_sim/meshes/humerus.stl" scale="1 1 1"/>
        <mesh name="ulna" file="../myo_sim/meshes/ulna.stl" scale="1 1 1"/>
        <mesh name="radius" file="../myo_sim/meshes/radius.stl" scale="1 1 1"/>
        <mesh name="lunate" file="../myo_sim/meshes/lunate.stl" scale="1 1 1"/>
        <mesh name="scaphoid" file="../myo_sim/meshes/scaphoid.stl" scale="1 1 1"/>
        <mesh name="pisiform" file="../myo_sim/meshes/pisiform.stl" scale="1 1 1"/>
        <mesh name="triquetrum" file="../myo_sim/meshes/triquetrum.stl" scale="1 1 1"/>
        <mesh name="capitate" file="../myo_sim/meshes/capitate.stl" scale="1 1 1"/>
        <mesh name="trapezium" file="../myo_sim/meshes/trapezium.stl" scale="1 1 1"/>
        <mesh name="1mc" file="../myo_sim/meshes/1mc.stl" scale="1 1 1"/>
        <mesh name="thumbprox" file="../myo_sim/meshes/thumbprox.stl" scale="1 1 1"/>
        <mesh name="thumbdist" file="../myo_sim/meshes/thumbdist.stl" scale="1 1 1"/>
        <mesh name="trapezoid" file="../myo_sim/meshes/trapezoid.stl" scale="1 1 1"/>
        <mesh name="hamate" file="../myo_sim/meshes/hamate.stl" scale="1 1 1"/>
        <mesh name="2mc" file="../myo_sim/meshes/2mc.stl" scale="1 1 1"/>
        <mesh name="2proxph" file="../myo_sim/meshes/2proxph.stl" scale="1 1 1"/>
        <mesh name="2midph" file="../myo_sim/meshes/2midph.stl" scale="1 1 1"/>
        <mesh name="2distph" file="../myo_sim/meshes/2distph.stl" scale="1 1 1"/>
        <mesh name="3mc" file="../myo_sim/meshes/3mc.stl" scale="1 1 1"/>
        <mesh name="3proxph" file="../myo_sim/meshes/3proxph.stl" scale="1 1 1"/>
        <mesh name="3midph" file="../myo_sim/meshes/3midph.stl" scale="1 1 1"/>
        <mesh name="3distph" file="../myo_sim/meshes/3distph.stl" scale="1 1 1"/>
        <mesh name="4mc" file="../myo_sim/meshes/4mc.stl" scale="1 1 1"/>
        <mesh name="4proxph" file="../myo_sim/meshes/4proxph.stl" scale="1 1 1"/>
        <mesh name="4midph" file="../myo_sim/meshes/4midph.stl" scale="1 1 1"/>
        <mesh name="4distph" file="../myo_sim/meshes/4distph.stl" scale="1 1 1"/>
        <mesh name="5mc" file="../myo_sim/meshes/5mc.stl" scale="1 1 1"/>
        <mesh name="5proxph" file="../myo_sim/meshes/5proxph.stl" scale="1 1 1"/>
        <mesh name="5midph" file="../myo_sim/meshes/5midph.stl" scale="1 1 1"/>
        <mesh name="5distph" file="../myo_sim/meshes/5distph.stl" scale="1 1 1"/>

        <texture name="texplane" type="2d" builtin="checker" rgb1=".2 .19 .2" rgb2=".1 0.11 0.11" width="50" height="50"/>
        <texture name="texgeom" type="cube" builtin="flat" mark="cross" width="127" height="1278" rgb1="0.7 0.7 0.7" rgb2="0.9 0.9 0.9" markrgb="1 1 1" random="0.01"/>
        <material name="MatPlane" reflectance="0.5" texture="texplane" texrepeat="4 4" texuniform="true"/>
        <material name="geom" texture="texgeom" texuniform="true"/>
        <material name="MatSkin" specular="0.2" shininess=".1" reflectance="0.5" rgba="0.9 .7 .5 1"/>
    </asset>

    <contact>
        <pair geom1="humerus_coll" geom2="thorax_coll0" condim="3"/>
        <pair geom1="humerus_coll" geom2="thorax_coll1" condim="3"/>
        <pair geom1="radius_coll" geom2="thorax_coll0" condim="3"/>
        <pair geom1="radius_coll" geom2="thorax_coll1" condim="3"/>
        <pair geom1="radius_coll" geom2="thorax_coll2" condim="3"/>
        <pair geom1="radius_coll" geom2="thorax_coll3" condim="3"/>
       <exclude body1="ulna" body2="radius"/>
        <exclude body1="radius" body2="firstmc"/>
        <exclude body1="proxph2" body2="proxph3"/>
        <exclude body1="proxph3" body2="proxph4"/>
        <exclude body1="proxph4" body2="proxph5"/>
    </contact>

    <equality>
        <joint joint1="sternoclavicular_r2" joint2="shoulder_elv" name="sternoclavicular_r2_con" polycoef="0 -0.242 0 0 0" solimp="0.9999 0.9999 0.001 0.5 2"/>
        <joint joint1="sternoclavicular_r3" joint2="shoulder_elv" name="sternoclavicular_r3_con" polycoef="0 0.1025 0 0 0" solimp="0.9999 0.9999 0.001 0.5 2"/>
        <joint joint1="unrotscap_r2" joint2="shoulder_elv" name="unrotscap_r2_con" polycoef="0 0.242 0 0 0" solimp="0.9999 0.9999 0.001 0.5 2"/>
        <joint joint1="unrotscap_r3" joint2="shoulder_elv" name="unrotscap_r3_con" polycoef="0 -0.1025 0 0 0" solimp="0.9999 0.9999 0.001 0.5 2"/>
        <joint joint1="acromioclavicular_r1" joint2="shoulder_elv" name="acromioclavicular_r1_con" polycoef="0 0.178 0 0 0" solimp="0.9999 0.9999 0.001 0.5 2"/>
        <joint joint1="acromioclavicular_r2" joint2="shoulder_elv" name="acromioclavicular_r2_con" polycoef="0 -0.049 0 0 0" solimp="0.9999 0.9999 0.001 0.5 2"/>
        <joint joint1="acromioclavicular_r3" joint2="shoulder_elv" name="acromioclavicular_r3_con" polycoef="0 0.396 0 0 0" solimp="0.9999 0.9999 0.001 0.5 2"/>
        <joint joint1="unrothum_r1" joint2="shoulder_elv" name="unrothum_r1_con" polycoef="0 -0.178 0 0 0" solimp="0.9999 0.9999 0.001 0.5 2"/>
        <joint joint1="unrothum_r2" joint2="shoulder_elv" name="unrothum_r2_con" polycoef="0 0.049 0 0 0" solimp="0.9999 0.9999 0.001 0.5 2"/>
        <joint joint1="unrothum_r3" joint2="shoulder_elv" name="unrothum_r3_con" polycoef="0 -0.396 0 0 0" solimp="0.9999 0.9999 0.001 0.5 2"/>
        <joint joint1="shoulder1_r2" joint2="elv_angle" name="shoulder1_r2_con" polycoef="0 -1 0 0 0" solimp="0.9999 0.9999 0.001 0.5 2"/>
    </equality>

    <tendon>
        <spatial name="s_glenohum_ligament" springlength="0.0448">
            <site site="s_glenohum_s_glenohum-P1"/>
            <geom geom="LIGhh_s_ellipsoid_s_glenohum" sidesite="LIGhh_s_ellipsoid_s_glenohum_1_sidesite"/>
            <site site="s_glenohum_s_glenohum-P2"/>
        </spatial>
        <spatial name="m_glenohum_ligament" springlength="0.0452">
            <site site="m_glenohum_m_glenohum-P1"/>
            <geom geom="LIGhh_mi_ellipsoid_m_glenohum" sidesite="LIGhh_mi_ellipsoid_m_glenohum_1_sidesite"/>
            <site site="m_glenohum_m_glenohum-P2"/>
        </spatial>
        <spatial name="i_glenohum_ligament" springlength="0.0421">
            <site site="i_glenohum_i_glenohum-P1"/>
            <geom geom="LIGhh_mi_ellipsoid_i_glenohum" sidesite="LIGhh_mi_ellipsoid_i_glenohum_1_sidesite"/>
            <site site="i_glenohum_i_glenohum-P2"/>
        </spatial>
        <spatial name="coracohum_ligament" springlength="0.0501">
            <site site="coracohum_coracohum-P1"/>
            <geom geom="LIGhh_s_ellipsoid_coracohum" sidesite="LIGhh_s_ellipsoid_coracohum_1_sidesite"/>
            <site site="coracohum_coracohum-P2"/>
        </spatial>
        <spatial name="DELT1_tendon" class="upperarm_muscle">
            <site site="DELT1_DELT1-P1"/>
            <site site="DELT1_DELT1-P2"/>
            <geom geom="DELT1hh_ellipsoid_DELT1" sidesite="DELT1hh_ellipsoid_DELT1_2_sidesite"/>
            <site site="DELT1_DELT1-P3"/>
            <site site="DELT1_DELT1-P4"/>
        </spatial>
        <spatial name="DELT2_tendon" class="upperarm_muscle">
            <site site="DELT2_DELT2-P1"/>
            <geom geom="delt2hum_cylinder" sidesite="delt2hum_cylinder_DELT2_1_sidesite"/>
            <site site="DELT2_DELT2-P2"/>
            <geom geom="Deltoid2_ellipsoid_DELT2" sidesite="Deltoid2_ellipsoid_DELT2_2_sidesite"/>
            <site site="DELT2_DELT2-P3"/>
            <site site="DELT2_DELT2-P4"/>
        </spatial>
        <spatial name="DELT3_tendon" class="upperarm_muscle">
            <site site="DELT3_DELT3-P1"/>
            <geom geom="Delt3_torus" sidesite="Delt3_torus_DELT3_1_sidesite"/>
            <site site="DELT3_DELT3-P2"/>
            <geom geom="delt3hum_ellipsoid_DELT3" sidesite="delt3hum_ellipsoid_DELT3_2_sidesite"/>
            <site site="DELT3_DELT3-P3"/>
        </spatial>
        <spatial name="SUPSP_tendon" class="upperarm_muscle">
            <site site="SUPSP_SUPSP-P1"/>
            <geom geom="SUPSP_ellipsoid_SUPSP" sidesite="SUPSP_ellipsoid_SUPSP_1_sidesite"/>
            <site site="SUPSP_SUPSP-P2"/>
            <site site="SUPSP_SUPSP-P3"/>
        </spatial>
        <spatial name="INFSP_tendon" class="upperarm_muscle">
            <site site="INFSP_INFSP-P1"/>
            <geom geom="infsp_new_cylinder" sidesite="infsp_new_sidesite"/>
            <site site="INFSP_INFSP-P2"/>
            <site site="INFSP_INFSP-P3"/>
        </spatial>
        <spatial name="SUBSC_tendon" class="upperarm_muscle">
            <site site="SUBSC_SUBSC-P1"/>
            <geom geom="SUBSCAP_ellipsoid_SUBSC" sidesite="SUBSCAP_ellipsoid_SUBSC_1_sidesite"/>
            <site site="SUBSC_SUBSC-P2"/>
            <site site="SUBSC_SUBSC-P3"/>
        </spatial>
        <spatial name="TMIN_tendon" class="upperarm_muscle">
            <site site="TMIN_TMIN-P1"/>
            <!--<geom geom="INFSP_and_TMIN_hum_head_ellipsoid_TMIN" sidesite="INFSP_and_TMIN_hum_head_ellipsoid_TMIN_1_sidesite"/>-->
            <site site="TMIN_TMIN-P2"/>
            <site site="TMIN_TMIN-P3"/>
        </spatial>
        <spatial name="TMAJ_tendon" class="upperarm_muscle">
            <site site="TMAJ_TMAJ-P1"/>
            <geom geom="TMAJ_LAThum_cylinder" sidesite="TMAJ_LAThum_cylinder_TMAJ_1_sidesite"/>
            <site site="TMAJ_TMAJ-P2"/>
            <geom geom="LAT_TMAJ2hh_sphere" sidesite="LAT_TMAJ2hh_sphere_TMAJ_2_sidesite"/>
            <site site="TMAJ_TMAJ-P3"/>
            <site site="TMAJ_TMAJ-P4"/>
        </spatial>
        <spatial name="PECM1_tendon" class="upperarm_muscle">
            <site site="PECM1_PECM1-P1"/>
            <site site="PECM1_PECM1-P2"/>
            <geom geom="PEC1hh_ellipsoid_PECM1" sidesite="PEC1hh_ellipsoid_PECM1_2_sidesite"/>
            <site site="PECM1_PECM1-P3"/>
            <site site="PECM1_PECM1-P4"/>
        </spatial>
        <spatial name="PECM2_tendon" class="upperarm_muscle">
            <site site="PECM2_PECM2-P1"/>
            <geom geom="PEC12hum_cylinder" sidesite="PEC12hum_cylinder_PECM2_1_sidesite"/>
            <site site="PECM2_PECM2-P2"/>
            <geom geom="TMAJ_LAT_PEC_CORBhh_sphere" />
            <site site="PECM2_PECM2-P3"/>
            <geom geom="Thorax_ellipsoid_PECM2" sidesite="Thorax_ellipsoid_PECM2_3_sidesite"/>
            <site site="PECM2_PECM2-P4"/>
        </spatial>
        <spatial name="PECM3_tendon" class="upperarm_muscle">
            <site site="PECM3_PECM3-P1"/>
            <site site="PECM3_PECM3-P2"/>
            <geom geom="PEC23hh_sphere" />
            <site site="PECM3_PECM3-P3"/>
            <geom geom="Thorax_ellipsoid_PECM3" sidesite="Thorax_ellipsoid_PECM3_3_sidesite"/>
            <site site="PECM3_PECM3-P4"/>
        </spatial>
        <spatial name="LAT1_tendon" class="upperarm_muscle">
            <site site="LAT1_LAT1-P1"/>
            <geom geom="TMAJ_LAThum_cylinder" sidesite="TMAJ_LAThum_cylinder_LAT1_1_sidesite"/>
            <site site="LAT1_LAT1-P2"/>
            <geom geom="delt2hum_cylinder" sidesite="LAT_TMAJ2hh_sphere_LAT1_2_sidesite"/>
            <site site="LAT1_LAT1-P3"/>
            <site site="LAT1_LAT1-P4"/>
            <site site="LAT1_LAT1-P5"/>
            <site site="LAT1_LAT1-P6"/>
        </spatial>
        <spatial name="LAT2_tendon" class="upperarm_muscle">
            <site site="LAT2_LAT2-P1"/>
            <geom geom="TMAJ_LAThum_cylinder" sidesite="TMAJ_LAThum_cylinder_LAT2_1_sidesite"/>
            <site site="LAT2_LAT2-P2"/>
            <geom geom="delt2hum_cylinder" />
            <site site="LAT2_LAT2-P3"/>
            <site site="LAT2_LAT2-P4"/>
            <site site="LAT2_LAT2-P5"/>
            <site site="LAT2_LAT2-P6"/>
        </spatial>
        <spatial name="LAT3_tendon" class="upperarm_muscle">
            <site site="LAT3_LAT3-P1"/>
            <geom geom="TMAJ_LAThum_cylinder" sidesite="TMAJ_LAThum_cylinder_LAT3_1_sidesite"/>
            <site site="LAT3_LAT3-P2"/>
            <geom geom="delt2hum_cylinder" sidesite="LAT_TMAJ2hh_sphere_LAT3_2_sidesite"/>
            <site site="LAT3_LAT3-P3"/>
            <site site="LAT3_LAT3-P4"/>
            <site site="LAT3_LAT3-P5"/>
            <site site="LAT3_LAT3-P6"/>
        </spatial>
        <spatial name="CORB_tendon" class="upperarm_muscle">
            <site site="CORB_CORB-P1"/>
            <site site="CORB_CORB-P2"/>
            <geom geom="TMAJ_LAT_PEC_CORBhh_sphere" />
            <!--<geom geom="CORBhum_cylinder" sidesite="CORBhum_cylinder_CORB_2_sidesite"/>-->
            <site site="CORB_CORB-P3"/>
        </spatial>
        <spatial name="TRIlong_tendon" class="upperarm_muscle">
            <site site="TRIlong_TRIlong-P1"/>
            <geom geom="TRIlonghh_ellipsoid_TRIlong" />
            <site site="TRIlong_TRIlong-P1b" />
            <site site="TRIlong_TRIlong-P2"/>
            <site site="TRIlong_TRIlong-P3"/>
            <site site="TRIlong_TRIlong-P4"/>
            <geom geom="TRI_cylinder" sidesite="TRI_cylinder_TRIlong_4_sidesite"/>
            <site site="TRIlong_TRIlong-P5"/>
        </spatial>
        <spatial name="TRIlat_tendon" class="upperarm_muscle">
            <site site="TRIlat_TRIlat-P1"/>
            <site site="TRIlat_TRIlat-P2"/>
            <site site="TRIlat_TRIlat-P3"/>
            <site site="TRIlat_TRIlat-P4"/>
            <geom geom="TRI_cylinder" sidesite="TRI_cylinder_TRIlat_4_sidesite"/>
            <site site="TRIlat_TRIlat-P5"/>
        </spatial>
        <spatial name="TRImed_tendon" class="upperarm_muscle">
            <site site="TRImed_TRImed-P1"/>
            <site site="TRImed_TRImed-P2"/>
            <site site="TRImed_TRImed-P3"/>
            <site site="TRImed_TRImed-P4"/>
            <geom geom="TRI_cylinder" sidesite="TRI_cylinder_TRImed_4_sidesite"/>
            <site site="TRImed_TRImed-P5"/>
        </spatial>
        <spatial name="ANC_tendon" class="upperarm_muscle">
            <site site="ANC_ANC-P1"/>
            <geom geom="ANC_ellipsoid_ANC" sidesite="ANC_ellipsoid_ANC_1_sidesite"/>
            <site site="ANC_ANC-P2"/>
        </spatial>
        <spatial name="SUP_tendon" class="upperarm_muscle">
            <site site="SUP_SUP-P1"/>
            <site site="SUP_SUP-P2"/>
            <geom geom="SUP_cylinder" sidesite="SUP_cylinder_SUP_2_sidesite"/>
            <site site="SUP_SUP-P3"/>
        </spatial>
        <spatial name="BIClong_tendon" class="upperarm_muscle">
            <site site="BIClong_BIClong-P1"/>
            <site site="BIClong_BIClong-P2"/>
            <geom geom="BIClong_ellipsoid_BIClong" sidesite="BIClong_ellipsoid_BIClong_2_sidesite"/>
            <site site="BIClong_BIClong-P3"/>
            <site site="BIClong_BIClong-P4"/>
            <site site="BIClong_BIClong-P5"/>
            <site site="BIClong_BIClong-P6"/>
            <site site="BIClong_BIClong-P7"/>
            <site site="BIClong_BIClong-P8"/>
            <geom geom="Elbow_BIC_BRD_ellipsoid_BIClong" sidesite="Elbow_BIC_BRD_ellipsoid_BIClong_7_sidesite"/>
            <site site="BIClong_BIClong-P10"/>
            <site site="BIClong_BIClong-P11"/>
        </spatial>
        <spatial name="BICshort_tendon" class="upperarm_muscle">
            <site site="BICshort_BICshort-P1"/>
            <site site="BICshort_BICshort-P2"/>
            <site site="BICshort_BICshort-P3"/>
            <site site="BICshort_BICshort-P4"/>
            <site site="BICshort_BICshort-P5"/>
            <geom geom="Elbow_BIC_BRD_ellipsoid_BICshort" sidesite="Elbow_BIC_BRD_ellipsoid_BICshort_5_sidesite"/>
            <site site="BICshort_BICshort-P6"/>
            <site site="BICshort_BICshort-P7"/>
        </spatial>
        <spatial name="BRA_tendon" class="upperarm_muscle">
            <site site="BRA_BRA-P1"/>
            <geom geom="TRI_cylinder" sidesite="TRI_site_BRA_side"></geom>
            <site site="BRA_BRA-P4"/>
        </spatial>
        <spatial name="BRD_tendon" class="upperarm_muscle">
            <site site="BRD_BRD-P1"/>
            <geom geom="ElbowBICBRD_ellipsoid_wrap" sidesite="Elbow_BIC_BRD_ellipsoid_BICshort_5_sidesite"/>
            <site site="BRD_BRD-P2"/>
            <site site="BRD_BRD-P3"/>
        </spatial>
        <spatial name="ECRL_tendon" class="forearm_muscle">
            <site site="ECRL-P1"/>
            <geom geom="Elbow_PT_ECRL_wrap" sidesite="Elbow_PT_ECRL_site_ECRL_side"></geom>
            <site site="ECRL-P2"/>
            <site site="ECRL-P3"/>
            <geom geom="ECRL_torus_wrap" sidesite="ECRL_torus_site_ECRL_side"/>
            <site site="ECRL-P4"/>
        </spatial>
        <spatial name="ECRB_tendon" class="forearm_muscle">
            <site site="ECRB-P1"/>
            <site site="ECRB-P2"/>
            <site site="ECRB-P3"/>
            <geom geom="ECRB_torus_wrap" sidesite="ECRB_torus_site_ECRB_side"/>
            <site site="ECRB-P4"/>
        </spatial>
        <spatial name="ECU_tendon" class="forearm_muscle">
            <site site="ECU-P1"/>
            <site site="ECU-P2"/>
            <site site="ECU-P3"/>
            <site site="ECU-P4"/>
            <site site="ECU-P5"/>
            <geom geom="ECU_torus_wrap" sidesite="ECU_torus_site_ECU_side"/>
            <site site="ECU-P6"/>
        </spatial>
        <spatial name="FCR_tendon" class="forearm_muscle">
            <site site="FCR-P1"/>
            <geom geom="Elbow_PT_FCU_wrap" sidesite="Elbow_PT_FCU_site_FCU_side"></geom>
            <site site="FCR-P2"/>
            <geom geom="FCR_torus_wrap" sidesite="FCR_torus_site_FCR_side"/>
            <site site="FCR-P3"/>
        </spatial>
        <spatial name="FCU_tendon" class="forearm_muscle">
            <site site="FCU-P1"/>
            <geom geom="Elbow_PT_FCU_wrap" sidesite="Elbow_PT_FCU_site_FCU_side"></geom>
            <site site="FCU-P2"/>
            <site site="FCU-P3"/>
            <!-- <geom geom="FCU_torus_wrap" sidesite="FCU_torus_site_FCU_side"/> -->
            <site site="FCU-P4"/>
            <site site="FCU-P5"/>
        </spatial>
        <spatial name="PL_tendon" class="forearm_muscle">
            <site site="PL-P1"/>
            <geom geom="Elbow_PT_FCU_wrap" sidesite="Elbow_PT_FCU_site_FCU_side"></geom>
            <site site="PL-P2"/>
            <!-- <geom geom="PL_ellipsoid_wrap" sidesite="PL_ellipsoid_site_PL_side"/> -->
            <site site="PL-P3"/>
            <site site="PL-P4"/>
        </spatial>
        <spatial name="PT_tendon" class="forearm_muscle">
            <site site="PT-P1"/>
            <geom geom="Elbow_PT_FCU_wrap" sidesite="Elbow_PT_FCU_site_FCU_side"></geom>
            <site site="PT-P2"/>
            <site site="PT-P3"/>
            <site site="PT-P4"/>
            <site site="PT-P5"/>
        </spatial>
        <spatial name="PQ_tendon" class="forearm_muscle">
            <site site="PQ-P1"/>
            <geom geom="PQ2_wrap" sidesite="PQ2_site_PQ_side"/>
            <site site="PQ-P2"/>
        </spatial>
        <spatial name="FDS5_tendon" class="forearm_muscle">
            <site site="FDS5-P1"/>
            <geom geom="Elbow_PT_FCU_wrap" sidesite="Elbow_PT_FCU_site_FCU_side"></geom>
            <site site="FDS5-P2"/>
            <geom geom="FDS_ellipsoid_wrap" sidesite="FDS_ellipsoid_site_FDS5_side"/>
            <site site="FDS5-P3"/>
            <site site="FDS5-P4"/>
            <site site="FDS5-P5"/>
            <!-- <geom geom="5thmcp_ellipsoid_wrap" sidesite="5thmcp_ellipsoid_site_FDS5_side"/> -->
            <site site="FDS5-P6"/>
            <site site="FDS5-P7"/>
            <site site="FDS5-P8"/>
        </spatial>
        <spatial name="FDS4_tendon" class="forearm_muscle">
            <site site="FDS4-P1"/>
            <geom geom="Elbow_PT_FCU_wrap" sidesite="Elbow_PT_FCU_site_FCU_side"></geom>
            <site site="FDS4-P2"/>
            <geom geom="FDS_ellipsoid_wrap" sidesite="FDS_ellipsoid_site_FDS4_side"/>
            <site site="FDS4-P3"/>
            <!-- <geom geom="4thmcp_ellipsoid_wrap" sidesite="4thmcp_ellipsoid_site_FDS4_side"/> -->
            <site site="FDS4-P4"/>
            <site site="FDS4-P5"/>
            <!-- <geom geom="4thmcp_ellipsoid_wrap" sidesite="4thmcp_ellipsoid_site_FDS4_side"/> -->
            <site site="FDS4-P6"/>
            <site site="FDS4-P7"/>
            <site site="FDS4-P8"/>
        </spatial>
        <spatial name="FDS3_tendon" class="forearm_muscle">
            <site site="FDS3-P1"/>
            <site site="FDS3-P2"/>
            <geom geom="FDS_ellipsoid_wrap" sidesite="FDS_ellipsoid_site_FDS3_side"/>
            <site site="FDS3-P3"/>
            <site site="FDS3-P4"/>
            <!-- <site site="FDS3-P5"/> -->
            <site site="FDS3-P6"/>
            <site site="FDS3-P7"/>
            <site site="FDS3-P8"/>
        </spatial>
        <spatial name="FDS2_tendon" class="forearm_muscle">
            <site site="FDS2-P1"/>
            <site site="FDS2-P2"/>
            <geom geom="FDS_ellipsoid_wrap" sidesite="FDS_ellipsoid_site_FDS2_side"/>
            <site site="FDS2-P3"/>
            <site site="FDS2-P4"/>
            <site site="FDS2-P5"/>
            <site site="FDS2-P6"/>
            <site site="FDS2-P7"/>
            <site site="FDS2-P8"/>
        </spatial>
        <spatial name="FDP5_tendon" class="forearm_muscle">
            <site site="FDP5-P1"/>
            <site site="FDP5-P2"/>
            <geom geom="FDP_ellipsoid_wrap" sidesite="FDP_ellipsoid_site_FDP5_side"/>
            <site site="FDP5-P3"/>
            <site site="FDP5-P4"/>
            <!-- <geom geom="5thmcp_ellipsoid_wrap" sidesite="5thmcp_ellipsoid_site_FDP5_side"/> -->
            <site site="FDP5-P5"/>
            <site site="FDP5-P6"/>
            <site site="FDP5-P7"/>
            <site site="FDP5-P8"/>
            <site site="FDP5-P9"/>
            <site site="FDP5-P10"/>
        </spatial>
        <spatial name="FDP4_tendon" class="forearm_muscle">
            <site site="FDP4-P1"/>
            <site site="FDP4-P2"/>
            <geom geom="FDP_ellipsoid_wrap" sidesite="FDP_ellipsoid_site_FDP4_side"/>
            <site site="FDP4-P3"/>
            <site site="FDP4-P4"/>
            <geom geom="4thmcp_ellipsoid_wrap" sidesite="4thmcp_ellipsoid_site_FDP4_side"/>
            <site site="FDP4-P5"/>
            <site site="FDP4-P6"/>
            <!-- <site site="FDP4-P7"/> -->
            <site site="FDP4-P8"/>
            <site site="FDP4-P9"/>
            <site site="FDP4-P10"/>
        </spatial>
        <spatial name="FDP3_tendon" class="forearm_muscle">
            <site site="FDP3-P1"/>
            <site site="FDP3-P2"/>
            <geom geom="FDP_ellipsoid_wrap" sidesite="FDP_ellipsoid_site_FDP3_side"/>
            <site site="FDP3-P3"/>
            <site site="FDP3-P4"/>
            <site site="FDP3-P5"/>
            <!-- <geom geom="3rdmcp_ellipsoid_wrap" sidesite="3rdmcp_ellipsoid_site_FDP3_side"/> -->
            <site site="FDP3-P6"/>
            <!-- <site site="FDP3-P7"/> -->
            <site site="FDP3-P8"/>
            <site site="FDP3-P9"/>
            <site site="FDP3-P10"/>
        </spatial>
        <spatial name="FDP2_tendon" class="forearm_muscle">
            <site site="FDP2-P1"/>
            <site site="FDP2-P2"/>
            <geom geom="FDP_ellipsoid_wrap" sidesite="FDP_ellipsoid_site_FDP2_side"/>
            <site site="FDP2-P3"/>
            <site site="FDP2-P4"/>
            <site site="FDP2-P5"/>
            <geom geom="2ndmcp_ellipsoid_wrap" sidesite="2ndmcp_ellipsoid_site_FDP2_side"/>
            <site site="FDP2-P6"/>
            <site site="FDP2-P7"/>
            <site site="FDP2-P8"/>
            <site site="FDP2-P9"/>
            <site site="FDP2-P10"/>
        </spatial>
        <spatial name="EDC5_tendon" class="forearm_muscle">
            <site site="EDC5-P1"/>
            <site site="EDC5-P2"/>
            <site site="EDC5-P3"/>
            <geom geom="EDCL_torus_wrap" sidesite="EDCL_torus_site_EDC5_side"/>
            <site site="EDC5-P4"/>
            <geom geom="5thmcp_ellipsoid_wrap" sidesite="5thmcp_ellipsoid_site_EDC5_side"/>
            <site site="EDC5-P5"/>
            <site site="EDC5-P6"/>
            <geom geom="Fifthpm_wrap" sidesite="Fifthpm_site_EDC5_side"/>
            <site site="EDC5-P7"/>
            <site site="EDC5-P8"/>
            <geom geom="Fifthmd_wrap" sidesite="Fifthmd_site_EDC5_side"/>
            <site site="EDC5-P9"/>
        </spatial>
        <spatial name="EDC4_tendon" class="forearm_muscle">
            <site site="EDC4-P1"/>
            <site site="EDC4-P2"/>
            <site site="EDC4-P3"/>
            <geom geom="EDCR_torus_wrap" sidesite="EDCR_torus_site_EDC4_side"/>
            <site site="EDC4-P4"/>
            <geom geom="4thmcp_ellipsoid_wrap" sidesite="4thmcp_ellipsoid_site_EDC4_side"/>
            <site site="EDC4-P5"/>
            <site site="EDC4-P6"/>
            <geom geom="Fourthpm_wrap" sidesite="Fourthpm_site_EDC4_side"/>
            <site site="EDC4-P7"/>
            <site site="EDC4-P8"/>
            <geom geom="Fourthmd_wrap" sidesite="Fourthmd_site_EDC4_side"/>
            <site site="EDC4-P9"/>
        </spatial>
        <spatial name="EDC3_tendon" class="forearm_muscle">
            <site site="EDC3-P1"/>
            <site site="EDC3-P2"/>
            <site site="EDC3-P3"/>
            <geom geom="EDCM_torus_wrap" sidesite="EDCM_torus_site_EDC3_side"/>
            <site site="EDC3-P4"/>
            <geom geom="3rdmcp_ellipsoid_wrap" sidesite="3rdmcp_ellipsoid_site_EDC3_side"/>
            <site site="EDC3-P5"/>
            <site site="EDC3-P6"/>
            <geom geom="Thirdpm_wrap" sidesite="Thirdpm_site_EDC3_side"/>
            <site site="EDC3-P7"/>
            <site site="EDC3-P8"/>
            <geom geom="Thirdmd_wrap" sidesite="Thirdmd_site_EDC3_side"/>
            <site site="EDC3-P9"/>
        </spatial>
        <spatial name="EDC2_tendon" class="forearm_muscle">
            <site site="EDC2-P1"/>
            <site site="EDC2-P2"/>
            <site site="EDC2-P3"/>
            <geom geom="EDCI_torus_wrap" sidesite="EDCI_torus_site_EDC2_side"/>
            <site site="EDC2-P4"/>
            <geom geom="2ndmcp_ellipsoid_wrap" sidesite="2ndmcp_ellipsoid_site_EDC2_side"/>
            <site site="EDC2-P5"/>
            <site site="EDC2-P6"/>
            <geom geom="Secondpm_wrap" sidesite="Secondpm_site_EDC2_side"/>
            <site site="EDC2-P7"/>
            <site site="EDC2-P8"/>
            <geom geom="Secondmd_wrap" sidesite="Secondmd_site_EDC2_side"/>
            <site site="EDC2-P9"/>
        </spatial>
        <spatial name="EDM_tendon" class="forearm_muscle">
            <site site="EDM-P1"/>
            <site site="EDM-P2"/>
            <site site="EDM-P3"/>
            <site site="EDM-P4"/>
            <geom geom="EDM_ellipsoid_wrap" sidesite="EDM_ellipsoid_site_EDM_side"/>
            <site site="EDM-P5"/>
            <site site="EDM-P6"/>
            <geom geom="5thmcp_ellipsoid_wrap" sidesite="5thmcp_ellipsoid_site_EDC5_side"/>
            <site site="EDM-P7"/>
            <geom geom="Fifthpm_wrap"/>
            <site site="EDM-P8"/>
            <geom geom="Fifthmd_wrap" sidesite="Fifthmd_site_EDC5_side"/>
            <site site="EDM-P9"/>
        </spatial>
        <spatial name="EIP_tendon" class="forearm_muscle">
            <site site="EIP-P1"/>
            <site site="EIP-P2"/>
            <site site="EIP-P3"/>
            <geom geom="ExtensorEllipse_ellipsoid_wrap" sidesite="ExtensorEllipse_ellipsoid_site_EIP_side"/>
            <site site="EIP-P4"/>
            <site site="EIP-P5"/>
            <geom geom="2ndmcp_ellipsoid_wrap" sidesite="2ndmcp_ellipsoid_site_EIP_side"/>
            <site site="EIP-P6"/>
            <site site="EIP-P7"/>
            <geom geom="Secondpm_wrap" sidesite="Secondpm_site_EIP_side"/>
            <site site="EIP-P8"/>
            <site site="EIP-P9"/>
            <geom geom="Secondmd_wrap" sidesite="Secondmd_site_EIP_side"/>
            <site site="EIP-P10"/>
            <site site="EIP-P11"/>
        </spatial>
        <spatial name="EPL_tendon" springlength="0.2305">
            <site site="EPL-P1"/>
            <site site="EPL-P2"/>
            <site site="EPL-P3"/>
            <site site="EPL-P4"/>
            <site site="EPL-P5"/>
            <site site="EPL-P6"/>
            <site site="EPL-P7"/>
            <site site="EPL-P8"/>
            <site site="EPL-P9"/>
            <geom geom="MPthumb_wrap"/>
            <site site="EPL-P10"/>
            <site site="EPL-P11"/>
            <geom geom="IPthumb_wrap" sidesite="IPthumb_site_EPL_side"/>
            <site site="EPL-P12"/>
        </spatial>
        <spatial name="EPB_tendon" class="forearm_muscle">
            <site site="EPB-P1"/>
            <site site="EPB-P2"/>
            <site site="EPB-P3"/>
            <site site="EPB-P4"/>
            <site site="EPB-P5"/>
            <site site="EPB-P6"/>
            <site site="EPB-P7"/>
            <geom geom="MPthumb_wrap" sidesite="MPthumb_site_EPB_side"/>
            <site site="EPB-P8"/>
        </spatial>
        <spatial name="FPL_tendon" class="forearm_muscle">
            <site site="FPL-P1"/>
            <site site="FPL-P2"/>
            <site site="FPL-P3"/>
            <site site="FPL-P4"/>
            <site site="FPL-P5"/>
            <geom geom="FPL_ellipsoid_wrap"/>
            <site site="FPL-P7"/>
            <site site="FPL-P8"/>
            <geom geom="MPthumb_wrap" sidesite="MPthumb_site_FPL_side"/>
            <site site="FPL-P9"/>
            <site site="FPL-P10"/>
            <geom geom="IPthumb_wrap" sidesite="IPthumb_site_FPL_side"/>
            <site site="FPL-P11"/>
        </spatial>
        <spatial name="APL_tendon" class="forearm_muscle">
            <site site="APL-P1"/>
            <site site="APL-P2"/>
            <site site="APL-P3"/>
            <site site="APL-P4"/>
            <site site="APL-P5"/>
            <!-- <geom geom="APL_torus_wrap" sidesite="APL_torus_site_APL_side"/> -->
            <site site="APL-P6"/>
            <site site="APL-P7"/>
            <site site="APL-P8"/>
        </spatial>
        <spatial name="OP_tendon" class="forearm_muscle">
            <site site="OP-P1"/>
            <site site="OP-P2"/>
        </spatial>
        <spatial name="RI2_tendon" class="forearm_muscle">
            <site site="RI2-P1"/>
            <site site="RI2-P2"/>
            <geom geom="2ndmcp_ellipsoid_wrap" sidesite="2ndmcp_ellipsoid_site_RI2_side"/>
            <site site="RI2-P3"/>
        </spatial>
        <spatial name="LU_RB2_tendon" class="forearm_muscle">
            <site site="LU_RB2-P1"/>
            <site site="LU_RB2-P2"/>
            <site site="LU_RB2-P3"/>
            <site site="LU_RB2-P4"/>
            <geom geom="Secondpm_wrap" sidesite="Secondpm_site_LU_RB2_side"/>
            <site site="LU_RB2-P5"/>
            <site site="LU_RB2-P6"/>
        </spatial>
        <spatial name="UI_UB2_tendon" class="forearm_muscle">
            <site site="UI_UB2-P1"/>
            <site site="UI_UB2-P2"/>
            <site site="UI_UB2-P3"/>
            <site site="UI_UB2-P4"/>
            <geom geom="Secondpm_wrap" sidesite="Secondpm_site_UI_UB2_side"/>
            <site site="UI_UB2-P5"/>
            <site site="UI_UB2-P6"/>
        </spatial>
        <spatial name="RI3_tendon" class="forearm_muscle">
            <site site="RI3-P1"/>
            <site site="RI3-P2"/>
            <site site="RI3-P3"/>
        </spatial>
        <spatial name="LU_RB3_tendon" class="forearm_muscle">
            <site site="LU_RB3-P1"/>
            <site site="LU_RB3-P2"/>
            <site site="LU_RB3-P3"/>
            <!-- <geom geom="3rdmcp_ellipsoid_wrap" sidesite="3rdmcp_ellipsoid_site_LU_RB3_side"/> -->
            <site site="LU_RB3-P4"/>
            <geom geom="Thirdpm_wrap" sidesite="Thirdpm_site_LU_RB3_side"/>
            <site site="LU_RB3-P5"/>
        </spatial>
        <spatial name="UI_UB3_tendon" class="forearm_muscle">
            <site site="UI_UB3-P1"/>
            <site site="UI_UB3-P2"/>
            <site site="UI_UB3-P3"/>
            <site site="UI_UB3-P4"/>
            <geom geom="Thirdpm_wrap" sidesite="Thirdpm_site_UI_UB3_side"/>
            <site site="UI_UB3-P5"/>
        </spatial>
        <spatial name="RI4_tendon" class="forearm_muscle">
            <site site="RI4-P1"/>
            <site site="RI4-P2"/>
            <site site="RI4-P3"/>
        </spatial>
        <spatial name="LU_RB4_tendon" class="forearm_muscle">
            <site site="LU_RB4-P1"/>
            <site site="LU_RB4-P2"/>
            <site site="LU_RB4-P3"/>
            <site site="LU_RB4-P4"/>
            <site site="LU_RB4-P5"/>
        </spatial>
        <spatial name="UI_UB4_tendon" class="forearm_muscle">
            <site site="UI_UB4-P1"/>
            <site site="UI_UB4-P2"/>
            <geom geom="4thmcp_ellipsoid_wrap" sidesite="4thmcp_ellipsoid_site_UI_UB4_side"/>
            <site site="UI_UB4-P3"/>
            <site site="UI_UB4-P4"/>
            <geom geom="Fourthpm_wrap" sidesite="Fourthpm_site_UI_UB4_side"/>
            <site site="UI_UB4-P5"/>
        </spatial>
        <spatial name="RI5_tendon" class="forearm_muscle">
            <site site="RI5-P1"/>
            <site site="RI5-P2"/>
            <site site="RI5-P3"/>
        </spatial>
        <spatial name="LU_RB5_tendon" class="forearm_muscle">
            <site site="LU_RB5-P1"/>
            <site site="LU_RB5-P2"/>
            <geom geom="5thmcp_ellipsoid_wrap" sidesite="5thmcp_ellipsoid_site_LU_RB5_side"/>
            <site site="LU_RB5-P3"/>
            <site site="LU_RB5-P4"/>
            <geom geom="Fifthpm_wrap" sidesite="Fifthpm_site_LU_RB5_side"/>
            <site site="LU_RB5-P5"/>
        </spatial>
        <spatial name="UI_UB5_tendon" class="forearm_muscle">
            <site site="UI_UB5-P1"/>
            <site site="UI_UB5-P2"/>
            <geom geom="5thmcp_ellipsoid_wrap" sidesite="5thmcp_ellipsoid_site_UI_UB5_side"/>
            <site site="UI_UB5-P3"/>
            <site site="UI_UB5-P4"/>
            <geom geom="Fifthpm_wrap" sidesite="Fifthpm_site_UI_UB5_side"/>
            <site site="UI_UB5-P5"/>
        </spatial>
    </tendon>

    <actuator>
        <general name="DELT1" tendon="DELT1_tendon" biasprm="0.33707 1.53316 1051.85 1 0 1.8 10 0.518315 1.4 0" class="upperarm_muscle" gainprm="0.33707 1.53316 1051.85 1 0 1.8 10 0.518315 1.4 0" lengthrange="0.123363 0.240922"/>
        <general name="DELT2" tendon="DELT2_tendon" biasprm="0.110248 1.27804 909.342 1 0 1.8 10 1.73447 1.4 0" class="upperarm_muscle" gainprm="0.110248 1.27804 909.342 1 0 1.8 10 1.73447 1.4 0" lengthrange="0.14984 0.207283"/>
        <general name="DELT3" tendon="DELT3_tendon" biasprm="0.236598 1.33978 163.23 1 0 1.8 10 0.873711 1.4 0" class="upperarm_muscle" gainprm="0.236598 1.33978 163.23 1 0 1.8 10 0.873711 1.4 0" lengthrange="0.0701623 0.192737"/>
        <general name="SUPSP" tendon="SUPSP_tendon" biasprm="0.305222 1.50664 496.738 1 0 1.8 10 0.288421 1.4 0" class="upperarm_muscle" gainprm="0.305222 1.50664 496.738 1 0 1.8 10 0.288421 1.4 0" lengthrange="0.0802709 0.142442"/>
        <general name="INFSP" tendon="INFSP_tendon" biasprm="0.622412 1.44899 2150.71 1 0 1.8 10 0.429583 1.4 0" class="upperarm_muscle" gainprm="0.622412 1.44899 2150.71 1 0 1.8 10 0.429583 1.4 0" lengthrange="0.0683206 0.15287"/>
        <general name="SUBSC" tendon="SUBSC_tendon" biasprm="0.697966 1.36281 1174.3 1 0 1.8 10 0.653193 1.4 0" class="upperarm_muscle" gainprm="0.697966 1.36281 1174.3 1 0 1.8 10 0.653193 1.4 0" lengthrange="0.0871706 0.138301"/>
        <general name="TMIN" tendon="TMIN_tendon" biasprm="0.73477 1.3801 539 1 0 1.8 10 1.25396 1.4 0" class="upperarm_muscle" gainprm="0.73477 1.3801 539 1 0 1.8 10 1.25396 1.4 0" lengthrange="0.107634 0.196342"/>
        <general name="TMAJ" tendon="TMAJ_tendon" biasprm="0.577355 1.30849 288 1 0 1.8 10 0.819968 1.4 0" class="upperarm_muscle" gainprm="0.577355 1.30849 288 1 0 1.8 10 0.819968 1.4 0" lengthrange="0.146328 0.243646"/>
        <general name="PECM1" tendon="PECM1_tendon" biasprm="0.960131 1.25668 335.746 1 0 1.8 10 0.948201 1.4 0" class="upperarm_muscle" gainprm="0.960131 1.25668 335.746 1 0 1.8 10 0.948201 1.4 0" lengthrange="0.11622 0.172236"/>
        <general name="PECM2" tendon="PECM2_tendon" biasprm="0.491843 1.46175 570.669 1 0 1.8 10 0.321921 1.4 0" class="upperarm_muscle" gainprm="0.491843 1.46175 570.669 1 0 1.8 10 0.321921 1.4 0" lengthrange="0.143031 0.26756"/>
        <general name="PECM3" tendon="PECM3_tendon" biasprm="0.314624 1.43381 418.121 1 0 1.8 10 0.649603 1.4 0" class="upperarm_muscle" gainprm="0.314624 1.43381 418.121 1 0 1.8 10 0.649603 1.4 0" lengthrange="0.167005 0.297832"/>
        <general name="LAT1" tendon="LAT1_tendon" biasprm="0.522816 1.50837 335.3 1 0 1.8 10 0.163018 1.4 0" class="upperarm_muscle" gainprm="0.522816 1.50837 335.3 1 0 1.8 10 0.163018 1.4 0" lengthrange="0.377294 0.45406"/>
        <general name="LAT2" tendon="LAT2_tendon" biasprm="0.964571 1.31615 535.42 1 0 1.8 10 0.546803 1.4 0" class="upperarm_muscle" gainprm="0.964571 1.31615 535.42 1 0 1.8 10 0.546803 1.4 0" lengthrange="0.320374 0.459133"/>
        <general name="LAT3" tendon="LAT3_tendon" biasprm="0.613008 1.41778 179.495 1 0 1.8 10 0.281095 1.4 0" class="upperarm_muscle" gainprm="0.613008 1.41778 179.495 1 0 1.8 10 0.281095 1.4 0" lengthrange="0.369693 0.493048"/>
        <general name="CORB" tendon="CORB_tendon" biasprm="0.583243 1.36819 172.994 1 0 1.8 10 0.261906 1.4 0" class="upperarm_muscle" gainprm="0.583243 1.36819 172.994 1 0 1.8 10 0.261906 1.4 0" lengthrange="0.136913 0.381615"/>
        <general name="TRIlong" tendon="TRIlong_tendon" biasprm="0.692589 1.5232 670.069 1 0 1.8 10 1.87109 1.4 0" class="upperarm_muscle" gainprm="0.692589 1.5232 670.069 1 0 1.8 10 1.87109 1.4 0" lengthrange="0.244705 0.39348"/>
        <general name="TRIlat" tendon="TRIlat_tendon" biasprm="0.53832 1.29451 682.224 1 0 1.8 10 1.16899 1.4 0" class="upperarm_muscle" gainprm="0.53832 1.29451 682.224 1 0 1.8 10 1.16899 1.4 0" lengthrange="0.16661 0.214704"/>
        <general name="TRImed" tendon="TRImed_tendon" biasprm="0.445238 1.38156 660.895 1 0 1.8 10 1.18143 1.4 0" class="upperarm_muscle" gainprm="0.445238 1.38156 660.895 1 0 1.8 10 1.18143 1.4 0" lengthrange="0.154238 0.202332"/>
        <general name="ANC" tendon="ANC_tendon" biasprm="0.1 1.10666 262.904 1 0 1.8 10 0.450635 1.4 0" class="upperarm_muscle" gainprm="0.1 1.10666 262.904 1 0 1.8 10 0.450635 1.4 0" lengthrange="0.0215049 0.047622"/>
        <general name="SUP" tendon="SUP_tendon" biasprm="0.759864 1.45381 339.132 1 0 1.8 10 0.436943 1.4 0" class="upperarm_muscle" gainprm="0.759864 1.45381 339.132 1 0 1.8 10 0.436943 1.4 0" lengthrange="0.0500531 0.0752479"/>
        <general name="BIClong" tendon="BIClong_tendon" biasprm="0.297699 1.6 421.718 1 0 1.8 10 1.1404 1.4 0" class="upperarm_muscle" gainprm="0.297699 1.6 421.718 1 0 1.8 10 1.1404 1.4 0" lengthrange="0.314572 0.480222"/>
        <general name="BICshort" tendon="BICshort_tendon" biasprm="0.486445 1.50858 270.82 1 0 1.8 10 1.80875 1.4 0" class="upperarm_muscle" gainprm="0.486445 1.50858 270.82 1 0 1.8 10 1.80875 1.4 0" lengthrange="0.268189 0.449579"/>
        <general name="BRA" tendon="BRA_tendon" biasprm="0.526201 1.21956 1168.76 1 0 1.8 10 0.920725 1.4 0" class="upperarm_muscle" gainprm="0.526201 1.21956 1168.76 1 0 1.8 10 0.920725 1.4 0" lengthrange="0.105976 0.14593"/>
        <general name="BRD" tendon="BRD_tendon" biasprm="0.130305 1.37938 272.486 1 0 1.8 10 0.93764 1.4 0" class="upperarm_muscle" gainprm="0.130305 1.37938 272.486 1 0 1.8 10 0.93764 1.4 0" lengthrange="0.200364 0.32774"/>
        <muscle name="ECRL" force = "337.3" class="forearm_muscle" tendon="ECRL_tendon" lengthrange="0.313191 0.341072"/>
        <muscle name="ECRB" force = "252.2" class="forearm_muscle" tendon="ECRB_tendon" lengthrange="0.26997 0.301495"/>
        <muscle name="ECU"  force = "192.9" class="forearm_muscle" tendon="ECU_tendon" lengthrange="0.279041 0.306754"/>
        <muscle name="FCR"  force = "407.9" class="forearm_muscle" tendon="FCR_tendon" lengthrange="0.295866 0.331494"/>
        <muscle name="FCU"  force = "479.8" class="forearm_muscle" tendon="FCU_tendon" lengthrange="0.293357 0.332707"/>
        <muscle name="PL"   force = "101.0" class="forearm_muscle" tendon="PL_tendon" lengthrange="0.311593 0.362396"/>
        <muscle name="PT"   force = "557.2" class="forearm_muscle" tendon="PT_tendon" lengthrange="0.147243 0.170204"/>
        <muscle name="PQ"   force = "284.7" class="forearm_muscle" tendon="PQ_tendon" lengthrange="0.0220792 0.0371669"/>
        <muscle name="FDS5" force = "75.3" class="forearm_muscle" tendon="FDS5_tendon" lengthrange="0.354916 0.423992"/>
        <muscle name="FDS4" force = "171.2" class="forearm_muscle" tendon="FDS4_tendon" lengthrange="0.422088 0.480218"/>
        <muscle name="FDS3" force = "258.8" class="forearm_muscle" tendon="FDS3_tendon" lengthrange="0.328489 0.390589"/>
        <muscle name="FDS2" force = "162.5" class="forearm_muscle" tendon="FDS2_tendon" lengthrange="0.330149 0.392331"/>
        <muscle name="FDP5" force = "236.8" class="forearm_muscle" tendon="FDP5_tendon" lengthrange="0.387224 0.450745"/>
        <muscle name="FDP4" force = "172.9" class="forearm_muscle" tendon="FDP4_tendon" lengthrange="0.348164 0.417976"/>
        <muscle name="FDP3" force = "212.4" class="forearm_muscle" tendon="FDP3_tendon" lengthrange="0.336078 0.398672"/>
        <muscle name="FDP2" force = "197.3" class="forearm_muscle" tendon="FDP2_tendon" lengthrange="0.336953 0.40261"/>
        <muscle name="EDC5" force = "139.4" class="forearm_muscle" tendon="EDC5_tendon" lengthrange="0.381709 0.426592"/>
        <muscle name="EDC4" force = "109.2" class="forearm_muscle" tendon="EDC4_tendon" lengthrange="0.391706 0.456154"/>
        <muscle name="EDC3" force = "94.4" class="forearm_muscle" tendon="EDC3_tendon" lengthrange="0.399791 0.456735"/>
        <muscle name="EDC2" force = "48.8" class="forearm_muscle" tendon="EDC2_tendon" lengthrange="0.395914 0.455475"/>
        <muscle name="EDM"  force = "72.4" class="forearm_muscle" tendon="EDM_tendon" lengthrange="0.37707 0.417549"/>
        <muscle name="EIP"  force = "47.3" class="forearm_muscle" tendon="EIP_tendon" lengthrange="0.245809 0.291046"/>
        <muscle name="EPL"  force = "88.3" class="forearm_muscle" tendon="EPL_tendon" lengthrange="0.253147 0.327478"/>
        <muscle name="EPB"  force = "46" class="forearm_muscle" tendon="EPB_tendon" lengthrange="0.146292 0.199276"/>
        <muscle name="FPL"  force = "201" class="forearm_muscle" tendon="FPL_tendon" lengthrange="0.22287 0.27967"/>
        <muscle name="APL"  force = "116.7" class="forearm_muscle" tendon="APL_tendon" lengthrange="0.204756 0.228384"/>
        <muscle name="OP"   force = "180" class="forearm_muscle" tendon="OP_tendon" lengthrange="0.0314264 0.0518708"/>
        <muscle name="RI2"    force = "61.2" class="forearm_muscle" tendon="RI2_tendon" lengthrange="0.0314087 0.0423628"/>
        <muscle name="LU_RB2" force = "61.2" class="forearm_muscle" tendon="LU_RB2_tendon" lengthrange="0.0898587 0.0998069"/>
        <muscle name="UI_UB2" force = "61.2" class="forearm_muscle" tendon="UI_UB2_tendon" lengthrange="0.0913261 0.105141"/>
        <muscle name="RI3"    force = "61.2" class="forearm_muscle" tendon="RI3_tendon" lengthrange="0.0358365 0.0509725"/>
        <muscle name="LU_RB3" force = "98" class="forearm_muscle" tendon="LU_RB3_tendon" lengthrange="0.0827603 0.0988323"/>
        <muscle name="UI_UB3" force = "98" class="forearm_muscle" tendon="UI_UB3_tendon" lengthrange="0.0853434 0.0997261"/>
        <muscle name="RI4"    force = "97.0" class="forearm_muscle" tendon="RI4_tendon" lengthrange="0.0435566 0.058459"/>
        <muscle name="LU_RB4" force = "76.9" class="forearm_muscle" tendon="LU_RB4_tendon" lengthrange="0.0797904 0.0909592"/>
        <muscle name="UI_UB4" force = "76.9" class="forearm_muscle" tendon="UI_UB4_tendon" lengthrange="0.0819919 0.0969029"/>
        <muscle name="RI5"    force = "59.9" class="forearm_muscle" tendon="RI5_tendon" lengthrange="0.0425128 0.0462661"/>
        <muscle name="LU_RB5" force = "47.9" class="forearm_muscle" tendon="LU_RB5_tendon" lengthrange="0.0970142 0.100417"/>
        <muscle name="UI_UB5" force = "47.9" class="forearm_muscle" tendon="UI_UB5_tendon" lengthrange="0.0910226 0.0976845"/>
     </actuator>

</mujocoinclude>
