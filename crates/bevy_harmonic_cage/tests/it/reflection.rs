//! What inspectors see: the plugin's components, settings and messages are registered for
//! reflection, with the type data that lets an inspector read them from the world.

use crate::common;

use std::any::TypeId;

use bevy::ecs::reflect::{ReflectComponent, ReflectResource};
use bevy::prelude::*;
use bevy_harmonic_cage::ProblemStage;
use bevy_harmonic_cage::harmonic_cage::{Method, Problem, SolverKind};
use bevy_harmonic_cage::prelude::*;
use common::*;

#[test]
fn components_settings_and_messages_are_registered_for_inspectors() {
    let (_dir, app, _, rig) = ready_rig("reflect", &u_file(16, 8.0), |_| {});
    let registry = app.world().resource::<AppTypeRegistry>().read();
    // `(name, TypeId)` for each type, the name for the failure message.
    macro_rules! types {
        ($($t:ty),* $(,)?) => { [$((stringify!($t), TypeId::of::<$t>())),*] };
    }
    // The first four are the components on the rig entity; the last three are the core's types
    // the plugin's components and messages hold (its `bevy_reflect` feature).
    let types = types![
        CageRig,
        CagePose,
        RigStatus,
        RigBinding,
        ClipPlayer,
        CageSettings,
        CageProblem,
        RigFailed,
        RigReady,
        RigWarning,
        ProblemStage,
        Problem,
        Method,
        SolverKind,
    ];
    for (name, id) in types {
        assert!(registry.get(id).is_some(), "{name} is not registered");
    }
    // Components an inspector can read off the rig entity, by reflection alone.
    let entity = app.world().entity(rig);
    for (name, id) in &types[..4] {
        let component = registry
            .get_type_data::<ReflectComponent>(*id)
            .unwrap_or_else(|| panic!("{name} reflects no component"));
        assert!(component.reflect(entity).is_some(), "{name} on the rig");
    }
    assert!(
        registry
            .get_type_data::<ReflectResource>(TypeId::of::<CageSettings>())
            .is_some(),
        "CageSettings reflects as a resource"
    );
}
