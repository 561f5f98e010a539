//! The effect planner: what a scene asks to be simulated, decided before anything is built.
//! A scene without translucent materials builds no profile table and traces no probe.

use crate::profile::ModelKind;
use crate::scene::desc::{LightDesc, MaterialDesc, SceneDesc};
use std::collections::BTreeSet;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct EffectPlan {
    /// Translucent materials in use, with their profile model and whether it is a slab.
    pub subsurface: Vec<(String, ModelKind, bool)>,
    /// Translucent materials that add single scattering.
    pub single_scattering: Vec<String>,
    /// Translucent materials applied by a texture made before the camera pass, with the method.
    pub texture_space: Vec<(String, crate::scene::desc::SubsurfaceMethod)>,
    /// What the scene asks that cannot show (said in the plan line).
    pub notes: Vec<String>,
}

impl EffectPlan {
    /// Plans from the materials that objects actually use.
    pub fn for_scene(desc: &SceneDesc) -> EffectPlan {
        let used: BTreeSet<&str> = desc.objects.iter().map(|o| o.material.as_str()).collect();
        let subsurface = desc
            .materials
            .iter()
            .filter(|(name, _)| used.contains(name.as_str()))
            .filter_map(|(name, m)| match m {
                MaterialDesc::Translucent {
                    model,
                    thickness_mm,
                    ..
                } => Some((name.clone(), *model, thickness_mm.is_some())),
                _ => None,
            })
            .collect();
        let single_scattering = desc
            .materials
            .iter()
            .filter(|(name, m)| {
                used.contains(name.as_str())
                    && matches!(
                        m,
                        MaterialDesc::Translucent {
                            single_scattering: true,
                            ..
                        }
                    )
            })
            .map(|(name, _)| name.clone())
            .collect();
        let texture_space = desc
            .materials
            .iter()
            .filter(|(name, _)| used.contains(name.as_str()))
            .filter_map(|(name, m)| match m {
                MaterialDesc::Translucent { method, model, .. }
                    if *method != crate::scene::desc::SubsurfaceMethod::Probe
                        && *model != ModelKind::RandomWalk =>
                {
                    Some((name.clone(), *method))
                }
                _ => None,
            })
            .collect();
        // A random walk finds light only by leaving through its boundary; through a smooth one
        // it leaves along one refracted direction, which never meets a point, spot or
        // directional light: with only those, the object is black.
        let area_or_sky = desc
            .lights
            .iter()
            .any(|l| matches!(l, LightDesc::Environment { .. }))
            || desc.objects.iter().any(|o| {
                matches!(
                    desc.materials.get(&o.material),
                    Some(MaterialDesc::Emitter { .. })
                )
            });
        let notes = if area_or_sky {
            Vec::new()
        } else {
            desc.materials
                .iter()
                .filter(|(name, m)| {
                    used.contains(name.as_str())
                        && matches!(m, MaterialDesc::Translucent { model: ModelKind::RandomWalk, alpha, .. } if *alpha < 1e-3)
                })
                .map(|(name, _)| format!(
                    "material `{name}` renders black: a random walk leaves a smooth boundary along one refracted direction, which never meets a point, spot or directional light (give the boundary alpha > 0, or add an area or environment light)"
                ))
                .collect()
        };
        EffectPlan {
            subsurface,
            single_scattering,
            texture_space,
            notes,
        }
    }

    pub fn needs_subsurface(&self) -> bool {
        !self.subsurface.is_empty()
    }

    /// The one line printed before rendering.
    pub fn summary(&self) -> String {
        let mut line = self.line();
        for note in &self.notes {
            line += &format!("; {note}");
        }
        line
    }

    fn line(&self) -> String {
        if self.subsurface.is_empty() {
            return "plan: surface lighting only".to_string();
        }
        let names = |walk: bool| -> Vec<String> {
            self.subsurface
                .iter()
                .filter(|(_, m, _)| (*m == ModelKind::RandomWalk) == walk)
                .filter(|(n, _, _)| !self.texture_space.iter().any(|(t, _)| t == n))
                .map(|(n, m, _)| {
                    if walk {
                        n.clone()
                    } else {
                        format!("{n}: {m:?}")
                    }
                })
                .collect()
        };
        let (profiles, walks) = (names(false), names(true));
        let slabs: Vec<&str> = self
            .subsurface
            .iter()
            .filter(|s| s.2)
            .map(|s| s.0.as_str())
            .collect();
        let mut line = "plan: surface lighting".to_string();
        if !profiles.is_empty() {
            line += &format!(
                " + subsurface multiple scattering by probe sampling ({})",
                profiles.join(", ")
            );
        }
        if !self.texture_space.is_empty() {
            let named: Vec<String> = self
                .texture_space
                .iter()
                .map(|(n, m)| format!("{n}: {}", m.name()))
                .collect();
            line += &format!(
                " + subsurface light from textures made before the camera pass ({}; atlas, irradiance and blur per object, sizes below)",
                named.join(", ")
            );
        }
        if !walks.is_empty() {
            line += &format!(" + volumetric random walk ({})", walks.join(", "));
        }
        if !self.single_scattering.is_empty() {
            line += &format!(
                " + single scattering ({})",
                self.single_scattering.join(", ")
            );
        }
        if !slabs.is_empty() {
            line += &format!(" + transmission through thin slabs ({})", slabs.join(", "));
        }
        line
    }
}
