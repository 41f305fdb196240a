//! The OPC UA server (async-opcua: pure Rust, tokio, RustCrypto for the security
//! policies, maintained by the FreeOpcUa project): the machine's information model,
//! organised as OPC 40010-1 (Robotics) describes a motion device system, the PLCopen
//! group blocks as methods, and the security the machine needs.
//!
//! The model uses 40010-1's structure and browse names (MotionDeviceSystem,
//! MotionDevices, Axes with ParameterSet/ActualPosition and ActualSpeed, PowerTrains with
//! Motor and Gear, SafetyStates with EmergencyStop) as plain objects and variables: the
//! companion's type nodes are not loaded, so a client browses by name, not by type.
//!
//! The variables hold the machine's state as of its latest snapshot (one every 10 ms of
//! simulated time, and one after every command): the server sets them, with the
//! simulated time as their source timestamp, and the subscriptions are notified of each.
//! The library's own sampler would poll at 100 ms at best, so no variable but the
//! writable JetOpen has a read callback.

use std::path::PathBuf;
use std::str::FromStr;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use async_trait::async_trait;
use delta_twin_core::motion::{BufferMode, GroupCommand, MoveLimits, RefusalKind};
use delta_twin_core::sim::MachineState;
use nalgebra::Vector3;
use opcua::crypto::SecurityPolicy;
use opcua::nodes::AccessLevel;
use opcua::server::address_space::{MethodBuilder, ObjectBuilder, VariableBuilder};
use opcua::server::authenticator::{AuthManager, Password, UserToken};
use opcua::server::diagnostics::NamespaceMetadata;
use opcua::server::node_manager::memory::{simple_node_manager, SimpleNodeManager};
use opcua::server::{ServerBuilder, ServerEndpoint, ServerHandle, ServerUserToken, SubscriptionCache, ANONYMOUS_USER_TOKEN_ID};
use opcua::types::{
    DataTypeId, DataValue, DateTime, Error as UaError, MessageSecurityMode, NodeId, ObjectId, QualifiedName, StatusCode, UAString,
    UserTokenPolicy, UserTokenType, Variant,
};
use opcua::types::{EUInformation, ExtensionObject, LocalizedText, VariableTypeId};

use crate::machine_thread::{Answer, MachineLink, Request, MAX_STEP_SAMPLES};
use crate::users::{Role, Users};

pub const NAMESPACE: &str = "urn:delta-twin:machine";

/// Where and how the server listens.
#[derive(Debug, Clone)]
pub struct OpcUaOptions {
    pub host: String,
    pub port: u16,
    pub pki_dir: PathBuf,
    pub users: Users,
    /// An endpoint without security (loopback only, anonymous may read).
    pub allow_unsecured: bool,
}

/// Users and roles: observers read, operators also call and write, anonymous reads
/// only and only where an unsecured endpoint was asked for.
struct TwinAuth {
    users: Users,
}

#[async_trait]
impl AuthManager for TwinAuth {
    async fn authenticate_anonymous_token(&self, endpoint: &ServerEndpoint) -> Result<(), UaError> {
        if endpoint.user_token_ids.contains(ANONYMOUS_USER_TOKEN_ID) {
            Ok(())
        } else {
            Err(UaError::new(StatusCode::BadIdentityTokenRejected, "anonymous sessions are not allowed on this endpoint"))
        }
    }

    async fn authenticate_username_identity_token(
        &self,
        _: &ServerEndpoint,
        username: &str,
        password: &Password,
    ) -> Result<UserToken, UaError> {
        match self.users.check(username, password.get()) {
            Some(_) => Ok(UserToken(username.to_string())),
            None => {
                log::warn!("refused user {username:?}: unknown user or wrong password");
                Err(UaError::new(StatusCode::BadUserAccessDenied, "unknown user or wrong password"))
            }
        }
    }

    fn effective_user_access_level(&self, token: &UserToken, level: AccessLevel, _: &NodeId) -> AccessLevel {
        if self.users.role(&token.0) == Some(Role::Operator) {
            level
        } else {
            level - AccessLevel::CURRENT_WRITE
        }
    }

    fn is_user_executable(&self, token: &UserToken, _: &NodeId) -> bool {
        self.users.role(&token.0) == Some(Role::Operator)
    }

    fn user_token_policies(&self, endpoint: &ServerEndpoint) -> Vec<UserTokenPolicy> {
        let mut out = Vec::new();
        if endpoint.user_token_ids.contains(ANONYMOUS_USER_TOKEN_ID) {
            out.push(UserTokenPolicy {
                policy_id: UAString::from("anonymous"),
                token_type: UserTokenType::Anonymous,
                issued_token_type: UAString::null(),
                issuer_endpoint_url: UAString::null(),
                security_policy_uri: UAString::null(),
            });
        }
        if !self.users.is_empty() {
            out.push(UserTokenPolicy {
                policy_id: opcua::server::authenticator::user_pass_security_policy_id(endpoint),
                token_type: UserTokenType::UserName,
                issued_token_type: UAString::null(),
                issuer_endpoint_url: UAString::null(),
                // the password is encrypted with the endpoint's policy; on the unsecured
                // endpoint, with Basic256Sha256 all the same
                security_policy_uri: if endpoint.security_policy == SecurityPolicy::None.to_string() {
                    UAString::from(SecurityPolicy::Basic256Sha256.to_uri())
                } else {
                    UAString::from(SecurityPolicy::from_str(&endpoint.security_policy).map_or("", |p| p.to_uri()))
                },
            });
        }
        out
    }
}

/// Builds the server: endpoints, certificates, users, the information model.
pub fn build(link: Arc<MachineLink>, options: &OpcUaOptions) -> Result<(opcua::server::Server, ServerHandle), String> {
    let user_ids: Vec<String> = options.users.names().cloned().collect();
    let mut builder = ServerBuilder::new()
        .application_name("delta-twin")
        .application_uri("urn:delta-twin:server")
        .product_uri("urn:delta-twin")
        .create_sample_keypair(true)
        .certificate_path("own/cert.der")
        .private_key_path("private/private.pem")
        .pki_dir(options.pki_dir.clone())
        .trust_client_certs(false)
        .host(options.host.clone())
        .port(options.port)
        .discovery_urls(vec![format!("opc.tcp://{}:{}/", options.host, options.port)])
        .with_authenticator(Arc::new(TwinAuth { users: options.users.clone() }))
        .with_node_manager(simple_node_manager(
            NamespaceMetadata { namespace_uri: NAMESPACE.to_owned(), ..Default::default() },
            "delta-twin",
        ));
    for name in &user_ids {
        builder =
            builder.add_user_token(name.clone(), ServerUserToken::user_pass(name.clone(), String::from("(checked by the users file)")));
    }
    // subscriptions at a PLC's or an HMI's own rate, down to 10 ms (ten control
    // samples; the library's default floor is 100 ms)
    builder = builder.subscription_poll_interval_ms(5);
    builder.limits_mut().subscriptions.min_sampling_interval_ms = 10.0;
    builder.limits_mut().subscriptions.min_publishing_interval_ms = 10.0;
    // a second of 10 ms samples may wait in a monitored item's queue, and as many
    // notification messages for a client that publishes late (the library keeps 10 and 20)
    builder.limits_mut().subscriptions.max_monitored_item_queue_size = 100;
    builder.limits_mut().subscriptions.max_queued_notifications = 100;
    builder = builder
        .add_endpoint(
            "basic256sha256",
            ServerEndpoint::new("/", SecurityPolicy::Basic256Sha256, MessageSecurityMode::SignAndEncrypt, &user_ids),
        )
        .add_endpoint(
            "aes256sha256rsapss",
            ServerEndpoint::new("/", SecurityPolicy::Aes256Sha256RsaPss, MessageSecurityMode::SignAndEncrypt, &user_ids),
        )
        .default_endpoint("basic256sha256");
    if options.allow_unsecured {
        let mut ids = user_ids.clone();
        ids.push(ANONYMOUS_USER_TOKEN_ID.to_string());
        builder = builder.add_endpoint("none", ServerEndpoint::new("/", SecurityPolicy::None, MessageSecurityMode::None, &ids));
    }
    let (server, handle) = builder.build().map_err(|e| format!("the OPC UA server: {e}"))?;
    let manager = handle.node_managers().get_of_type::<SimpleNodeManager>().ok_or("the OPC UA server has no node manager")?;
    let ns = handle.get_namespace_index(NAMESPACE).ok_or("the OPC UA namespace is missing")?;
    let published = Arc::new(Published {
        manager: manager.clone(),
        subscriptions: handle.subscriptions().clone(),
        variables: Mutex::new(Vec::new()),
        epoch_ticks: DateTime::now().ticks(),
        link: link.clone(),
        last_refusal_id: NodeId::new(ns, "AxesGroup.LastRefusal"),
    });
    InformationModel { ns, manager: &manager, link, published: published.clone() }.add();
    published.drain();
    // the snapshots go out as they come, well inside the 10 ms they stand for
    tokio::spawn(async move {
        let mut tick = tokio::time::interval(Duration::from_millis(2));
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        loop {
            tick.tick().await;
            published.drain();
        }
    });
    Ok((server, handle))
}

/// A variable's value from the machine's state.
type Reader = Box<dyn Fn(&MachineState) -> Variant + Send + Sync>;

/// The variables that follow the machine's state, and where their values go: the address
/// space (for reads) and the subscriptions, one snapshot at a time, in order.
struct Published {
    manager: Arc<SimpleNodeManager>,
    subscriptions: Arc<SubscriptionCache>,
    variables: Mutex<Vec<(NodeId, Reader)>>,
    /// The wall clock when the server started, in OPC UA ticks (100 ns): a value's source
    /// timestamp is this plus its simulated time.
    epoch_ticks: i64,
    link: Arc<MachineLink>,
    last_refusal_id: NodeId,
}

impl Published {
    /// Every snapshot the loop sent since the last call, oldest first, into the variables.
    /// Never called with the address space locked (a write callback holds it).
    fn drain(&self) {
        let variables = self.variables.lock().unwrap_or_else(|e| e.into_inner());
        self.link.drain_snapshots(|s| {
            let (source, server) = (self.source_time(s.t_s), DateTime::now());
            let values = variables.iter().map(|(id, read)| (id, None, stamped(read(s), source, server)));
            if let Err(code) = self.manager.set_values(&self.subscriptions, values) {
                log::error!("publishing the machine's state: {code}");
            }
        });
    }

    fn source_time(&self, t_s: f64) -> DateTime {
        DateTime::from(self.epoch_ticks + (t_s * 1e7).round() as i64)
    }

    /// Refuses a call the machine never saw (a bad argument): the reason goes to the
    /// server's log and to AxesGroup.LastRefusal.
    fn refuse(self: &Arc<Self>, code: StatusCode, reason: String, publish_now: bool) -> StatusCode {
        self.link.note(&format!("refused {reason}"));
        self.keep_refusal(reason, publish_now);
        code
    }

    /// Keeps a refusal's reason where a client reads it (AxesGroup.LastRefusal).
    /// `publish_now` is false where the address space is locked (a write callback): the
    /// reason is then set from a task of its own.
    fn keep_refusal(self: &Arc<Self>, reason: String, publish_now: bool) {
        let this = self.clone();
        let set = move || {
            let t = this.link.state().t_s;
            let value = stamped(Variant::from(reason), this.source_time(t), DateTime::now());
            let _ = this.manager.set_value(&this.subscriptions, &this.last_refusal_id, None, value);
        };
        if publish_now {
            set();
        } else if let Ok(runtime) = tokio::runtime::Handle::try_current() {
            runtime.spawn(async move { set() });
        }
    }

    /// Asks the machine; a refusal is noted, and the state after the answer published.
    fn ask(self: &Arc<Self>, command: GroupCommand, publish_now: bool) -> Result<u32, StatusCode> {
        let answer = waiting(|| ask(&self.link, command));
        if publish_now {
            self.drain();
        }
        // the machine logged its own refusal
        answer.map_err(|(code, reason)| {
            self.keep_refusal(reason, publish_now);
            code
        })
    }
}

fn stamped(value: Variant, source: DateTime, server: DateTime) -> DataValue {
    DataValue {
        value: Some(value),
        status: Some(StatusCode::Good),
        source_timestamp: Some(source),
        server_timestamp: Some(server),
        ..Default::default()
    }
}

/// Runs a call that waits for the machine without holding up the runtime's other tasks
/// (the other clients' calls, reads and connections): the worker hands them on first.
fn waiting<T>(call: impl FnOnce() -> T) -> T {
    match tokio::runtime::Handle::try_current() {
        Ok(h) if h.runtime_flavor() == tokio::runtime::RuntimeFlavor::MultiThread => tokio::task::block_in_place(call),
        _ => call(),
    }
}

struct InformationModel<'m> {
    ns: u16,
    manager: &'m Arc<SimpleNodeManager>,
    link: Arc<MachineLink>,
    published: Arc<Published>,
}

/// (UNECE common code, display name, description)
type Unit = (&'static str, &'static str, &'static str);
const DEGREE: Unit = ("DD", "°", "degree (angle)");
const DEGREE_PER_SECOND: Unit = ("E96", "°/s", "degree per second");
const AMPERE: Unit = ("AMP", "A", "ampere");
const VOLT: Unit = ("VLT", "V", "volt");
const NEWTON_METRE: Unit = ("NU", "N·m", "newton metre");
const MILLIMETRE: Unit = ("MMT", "mm", "millimetre");
const SECOND: Unit = ("SEC", "s", "second");
const MICROSECOND: Unit = ("B98", "µs", "microsecond");

fn deg(x: f64) -> Variant {
    Variant::Double(x.to_degrees())
}

fn mm(x: f64) -> Variant {
    Variant::Double(x * 1e3)
}

impl InformationModel<'_> {
    fn id(&self, path: &str) -> NodeId {
        NodeId::new(self.ns, path.to_string())
    }

    fn object(&self, path: &str, name: &str, parent: &NodeId) -> NodeId {
        let id = self.id(path);
        let space = self.manager.address_space();
        let mut space = space.write();
        ObjectBuilder::new(&id, QualifiedName::new(self.ns, name), name).component_of(parent.clone()).insert(&mut *space);
        id
    }

    /// A variable in a unit: its EngineeringUnits property (UNECE Recommendation 20's
    /// common code, as OPC UA Part 8 packs it into EUInformation.unitId).
    fn measured(
        &self,
        parent: &NodeId,
        path: &str,
        name: &str,
        unit: Unit,
        read: impl Fn(&MachineState) -> Variant + Send + Sync + 'static,
    ) {
        self.variable(parent, path, name, DataTypeId::Double, Variant::Double(0.0), read);
        let code = unit.0.bytes().fold(0i32, |id, c| (id << 8) | c as i32);
        let eu = EUInformation {
            namespace_uri: UAString::from("http://www.opcfoundation.org/UA/units/un/cefact"),
            unit_id: code,
            display_name: LocalizedText::from(unit.1),
            description: LocalizedText::from(unit.2),
        };
        let space = self.manager.address_space();
        let mut space = space.write();
        VariableBuilder::new(&self.id(&format!("{path}.EngineeringUnits")), QualifiedName::new(0, "EngineeringUnits"), "EngineeringUnits")
            .data_type(DataTypeId::EUInformation)
            .value(Variant::ExtensionObject(ExtensionObject::from_message(eu)))
            .has_type_definition(VariableTypeId::PropertyType)
            .property_of(self.id(path))
            .insert(&mut *space);
    }

    /// A variable that follows the machine's state (set from each snapshot).
    fn variable(
        &self,
        parent: &NodeId,
        path: &str,
        name: &str,
        data_type: DataTypeId,
        initial: Variant,
        read: impl Fn(&MachineState) -> Variant + Send + Sync + 'static,
    ) {
        let id = self.id(path);
        {
            let space = self.manager.address_space();
            let mut space = space.write();
            VariableBuilder::new(&id, QualifiedName::new(self.ns, name), name)
                .data_type(data_type)
                .value(initial)
                .component_of(parent.clone())
                .insert(&mut *space);
        }
        self.published.variables.lock().unwrap_or_else(|e| e.into_inner()).push((id, Box::new(read)));
    }

    fn add(self) {
        let objects: NodeId = ObjectId::ObjectsFolder.into();
        let device_set = self.object("DeviceSet", "DeviceSet", &objects);
        let system = self.object("DeltaTwin", "MotionDeviceSystem", &device_set);
        let devices = self.object("DeltaTwin.MotionDevices", "MotionDevices", &system);
        let delta = self.object("DeltaTwin.MotionDevices.Delta", "Delta", &devices);
        let axes = self.object("Delta.Axes", "Axes", &delta);
        let trains = self.object("Delta.PowerTrains", "PowerTrains", &delta);
        for i in 0..3 {
            let n = i + 1;
            let axis = self.object(&format!("Delta.Axes.Axis{n}"), &format!("Axis{n}"), &axes);
            let params = self.object(&format!("Delta.Axes.Axis{n}.ParameterSet"), "ParameterSet", &axis);
            let p = |name: &str| format!("Delta.Axes.Axis{n}.ParameterSet.{name}");
            self.measured(&params, &p("ActualPosition"), "ActualPosition", DEGREE, move |s| deg(s.outputs.theta_encoder_rad[i]));
            self.measured(&params, &p("ActualSpeed"), "ActualSpeed", DEGREE_PER_SECOND, move |s| deg(s.axis_speed_rad_s[i]));
            let train = self.object(&format!("Delta.PowerTrains.PowerTrain{n}"), &format!("PowerTrain{n}"), &trains);
            let motor = self.object(&format!("Delta.PowerTrains.PowerTrain{n}.Motor"), "Motor", &train);
            let mp = self.object(&format!("Delta.PowerTrains.PowerTrain{n}.Motor.ParameterSet"), "ParameterSet", &motor);
            let q = |name: &str| format!("Delta.PowerTrains.PowerTrain{n}.Motor.ParameterSet.{name}");
            self.measured(&mp, &q("MotorCurrent"), "MotorCurrent", AMPERE, move |s| Variant::Double(s.outputs.motor[i].current_a));
            self.measured(&mp, &q("MotorVoltage"), "MotorVoltage", VOLT, move |s| Variant::Double(s.outputs.motor[i].voltage_v));
            self.measured(&mp, &q("MotorAngle"), "MotorAngle", DEGREE, move |s| deg(s.outputs.motor_theta_rad[i]));
            self.variable(&mp, &q("EncoderCounts"), "EncoderCounts", DataTypeId::Int64, Variant::Int64(0), move |s| {
                Variant::Int64(s.motor_encoder_counts[i])
            });
            self.variable(&mp, &q("ArmEncoderCounts"), "ArmEncoderCounts", DataTypeId::Int64, Variant::Int64(0), move |s| {
                s.arm_encoder_counts.map_or(Variant::Empty, |c| Variant::Int64(c[i]))
            });
            let gear = self.object(&format!("Delta.PowerTrains.PowerTrain{n}.Gear"), "Gear", &train);
            let gp = self.object(&format!("Delta.PowerTrains.PowerTrain{n}.Gear.ParameterSet"), "ParameterSet", &gear);
            self.measured(
                &gp,
                &format!("Delta.PowerTrains.PowerTrain{n}.Gear.ParameterSet.GearTorque"),
                "GearTorque",
                NEWTON_METRE,
                move |s| Variant::Double(s.outputs.gear_torque_nm[i]),
            );
        }
        let platform = self.object("Delta.Platform", "Platform", &delta);
        for (k, axis) in ["X", "Y", "Z"].into_iter().enumerate() {
            self.measured(&platform, &format!("Delta.Platform.{axis}"), axis, MILLIMETRE, move |s| mm(s.outputs.platform_fk_m[k]));
            self.measured(&platform, &format!("Delta.Platform.Reference{axis}"), &format!("Reference{axis}"), MILLIMETRE, move |s| {
                mm(s.reference_m[k])
            });
            self.measured(&platform, &format!("Delta.Platform.Physics{axis}"), &format!("Physics{axis}"), MILLIMETRE, move |s| {
                mm(s.outputs.platform_m[k])
            });
        }
        let safety = self.object("DeltaTwin.SafetyStates", "SafetyStates", &system);
        let safety_state = self.object("DeltaTwin.SafetyStates.SafetyState", "SafetyState", &safety);
        let sp = self.object("DeltaTwin.SafetyStates.SafetyState.ParameterSet", "ParameterSet", &safety_state);
        self.variable(&sp, "SafetyState.EmergencyStop", "EmergencyStop", DataTypeId::Boolean, Variant::Boolean(false), |s| {
            Variant::Boolean(s.group.error_id == 1)
        });
        self.variable(&sp, "SafetyState.DrivesOn", "DrivesOn", DataTypeId::Boolean, Variant::Boolean(false), |s| {
            Variant::Boolean(s.group.drives_on)
        });

        let group = self.object("AxesGroup", "AxesGroup", &system);
        self.variable(&group, "AxesGroup.GroupState", "GroupState", DataTypeId::String, Variant::from("GroupDisabled"), |s| {
            Variant::from(s.group.state.name())
        });
        self.variable(&group, "AxesGroup.GroupStateCode", "GroupStateCode", DataTypeId::Byte, Variant::Byte(0), |s| {
            Variant::Byte(s.group.state.code())
        });
        self.variable(&group, "AxesGroup.ActiveCommand", "ActiveCommand", DataTypeId::String, Variant::from(""), |s| {
            Variant::from(s.group.active_command)
        });
        self.variable(&group, "AxesGroup.ActiveCommandId", "ActiveCommandId", DataTypeId::UInt32, Variant::UInt32(0), |s| {
            Variant::UInt32(s.group.active_id)
        });
        self.variable(&group, "AxesGroup.Progress", "Progress", DataTypeId::Double, Variant::Double(0.0), |s| {
            Variant::Double(s.group.progress)
        });
        self.variable(&group, "AxesGroup.Queued", "Queued", DataTypeId::UInt32, Variant::UInt32(0), |s| {
            Variant::UInt32(s.group.queued as u32)
        });
        self.variable(&group, "AxesGroup.ErrorID", "ErrorID", DataTypeId::UInt16, Variant::UInt16(0), |s| {
            Variant::UInt16(s.group.error_id)
        });
        self.measured(&group, "AxesGroup.SimulatedTime", "SimulatedTime", SECOND, |s| Variant::Double(s.t_s));
        self.variable(&group, "AxesGroup.Sample", "Sample", DataTypeId::UInt64, Variant::UInt64(0), |s| Variant::UInt64(s.sample));
        self.variable(&group, "AxesGroup.Overruns", "Overruns", DataTypeId::UInt64, Variant::UInt64(0), |s| {
            Variant::UInt64(s.figures.overruns)
        });
        self.measured(&group, "AxesGroup.JitterP99", "JitterP99", MICROSECOND, |s| Variant::Double(s.figures.jitter_p99_us));
        self.measured(&group, "AxesGroup.JitterMax", "JitterMax", MICROSECOND, |s| Variant::Double(s.figures.jitter_max_us));
        self.measured(&group, "AxesGroup.ComputeP99", "ComputeP99", MICROSECOND, |s| Variant::Double(s.figures.compute_p99_us));
        self.variable(&group, "AxesGroup.AchievedSpeed", "AchievedSpeed", DataTypeId::Double, Variant::Double(0.0), |s| {
            Variant::Double(s.figures.achieved_speed)
        });
        // the jet valve: a digital output the operator writes
        let jet = self.id("AxesGroup.JetOpen");
        {
            let space = self.manager.address_space();
            let mut space = space.write();
            VariableBuilder::new(&jet, QualifiedName::new(self.ns, "JetOpen"), "JetOpen")
                .data_type(DataTypeId::Boolean)
                .value(false)
                .access_level(AccessLevel::CURRENT_READ | AccessLevel::CURRENT_WRITE)
                .user_access_level(AccessLevel::CURRENT_READ | AccessLevel::CURRENT_WRITE)
                .component_of(group.clone())
                .insert(&mut *space);
        }
        // a write is an Aborting SetJet, run while the address space is locked, so the
        // value cannot be set from a snapshot before the writer reads it back: JetOpen is
        // read from the live state instead (and sampled by the library, at 100 ms at best)
        let link = self.link.clone();
        self.manager.inner().add_read_callback(jet.clone(), move |_, _, _| Ok(DataValue::new_now(link.state().group.jet_open)));
        let published = self.published.clone();
        self.manager.inner().add_write_callback(jet, move |value, _| match value.value {
            Some(Variant::Boolean(open)) => published
                .ask(GroupCommand::SetJet { open, buffer: BufferMode::Aborting }, false)
                .map_or_else(|code| code, |_| StatusCode::Good),
            _ => published.refuse(StatusCode::BadTypeMismatch, "JetOpen: write a Boolean".into(), false),
        });
        let link = self.link.clone();
        self.variable(&group, "AxesGroup.ErrorText", "ErrorText", DataTypeId::String, Variant::from(""), move |_| {
            Variant::from(link.error_text())
        });
        {
            let space = self.manager.address_space();
            let mut space = space.write();
            VariableBuilder::new(&self.published.last_refusal_id, QualifiedName::new(self.ns, "LastRefusal"), "LastRefusal")
                .data_type(DataTypeId::String)
                .value(Variant::from(""))
                .component_of(group.clone())
                .insert(&mut *space);
        }
        self.methods(&group);
    }

    fn method(
        &self,
        parent: &NodeId,
        name: &str,
        inputs: &[(&str, DataTypeId)],
        outputs: &[(&str, DataTypeId)],
        call: impl Fn(&[Variant]) -> Result<Vec<Variant>, StatusCode> + Send + Sync + 'static,
    ) {
        let id = self.id(&format!("AxesGroup.{name}"));
        {
            let space = self.manager.address_space();
            let mut space = space.write();
            let mut b = MethodBuilder::new(&id, QualifiedName::new(self.ns, name), name)
                .component_of(parent.clone())
                .executable(true)
                .user_executable(true);
            if !inputs.is_empty() {
                let args: Vec<_> = inputs.iter().map(|(n, t)| (*n, *t).into()).collect();
                b = b.input_args(&mut *space, &self.id(&format!("AxesGroup.{name}.InputArguments")), &args);
            }
            if !outputs.is_empty() {
                let args: Vec<_> = outputs.iter().map(|(n, t)| (*n, *t).into()).collect();
                b = b.output_args(&mut *space, &self.id(&format!("AxesGroup.{name}.OutputArguments")), &args);
            }
            b.insert(&mut *space);
        }
        self.manager.inner().add_method_callback(id, call);
    }

    fn methods(&self, group: &NodeId) {
        let simple = |command: GroupCommand| {
            let published = self.published.clone();
            move |_: &[Variant]| published.ask(command, true).map(|_| Vec::new())
        };
        self.method(group, "MC_GroupEnable", &[], &[], simple(GroupCommand::Enable));
        self.method(group, "MC_GroupDisable", &[], &[], simple(GroupCommand::Disable));
        self.method(group, "MC_GroupHome", &[], &[], simple(GroupCommand::Home));
        self.method(group, "MC_GroupReset", &[], &[], simple(GroupCommand::Reset));
        self.method(group, "EmergencyStop", &[], &[], simple(GroupCommand::EmergencyStop));
        for (name, relative) in [("MC_MoveLinearAbsolute", false), ("MC_MoveLinearRelative", true)] {
            let published = self.published.clone();
            let inputs = [
                ("X", DataTypeId::Double),
                ("Y", DataTypeId::Double),
                ("Z", DataTypeId::Double),
                ("Velocity", DataTypeId::Double),
                ("Acceleration", DataTypeId::Double),
                ("Jerk", DataTypeId::Double),
                ("BufferMode", DataTypeId::UInt32),
            ];
            self.method(group, name, &inputs, &[("CommandId", DataTypeId::UInt32)], move |args| {
                let parsed = Arguments::new(name, &inputs, args).and_then(|a| {
                    let v = a.doubles(0..6)?;
                    let buffer = a.buffer_mode(6)?;
                    let limits = MoveLimits::from_mm(v[3], v[4], v[5]).map_err(|(key, reason)| {
                        let argument = ["Velocity", "Acceleration", "Jerk"]
                            [["velocity", "acceleration", "jerk"].iter().position(|k| key.starts_with(k)).unwrap_or(0)];
                        a.invalid(format!("{argument} {reason}"))
                    })?;
                    Ok((Vector3::new(v[0], v[1], v[2]) * 1e-3, limits, buffer))
                });
                let (p, limits, buffer) = parsed.map_err(|(code, reason)| published.refuse(code, reason, true))?;
                let command = if relative {
                    GroupCommand::MoveRelative { distance_m: p, limits, buffer }
                } else {
                    GroupCommand::MoveAbsolute { position_m: p, limits, buffer }
                };
                published.ask(command, true).map(|id| vec![Variant::UInt32(id)])
            });
        }
        let published = self.published.clone();
        let inputs = [("Deceleration", DataTypeId::Double), ("Jerk", DataTypeId::Double)];
        self.method(group, "MC_GroupStop", &inputs, &[], move |args| {
            let parsed = Arguments::new("MC_GroupStop", &inputs, args).and_then(|a| {
                let v = a.doubles(0..2)?;
                if v.iter().any(|x| *x <= 0.0) {
                    return Err(a.invalid(format!("Deceleration and Jerk must be above 0, not {} and {}", v[0], v[1])));
                }
                Ok(v)
            });
            let v = parsed.map_err(|(code, reason)| published.refuse(code, reason, true))?;
            published.ask(GroupCommand::Stop { deceleration_m_s2: v[0] * 1e-3, jerk_m_s3: v[1] * 1e-3 }, true).map(|_| Vec::new())
        });
        let published = self.published.clone();
        let inputs = [("Open", DataTypeId::Boolean), ("BufferMode", DataTypeId::UInt32)];
        self.method(group, "SetJet", &inputs, &[], move |args| {
            let parsed = Arguments::new("SetJet", &inputs, args).and_then(|a| Ok((a.boolean(0)?, a.buffer_mode(1)?)));
            let (open, buffer) = parsed.map_err(|(code, reason)| published.refuse(code, reason, true))?;
            published.ask(GroupCommand::SetJet { open, buffer }, true).map(|_| Vec::new())
        });
        let link = self.link.clone();
        self.method(
            group,
            "MC_GroupReadActualPosition",
            &[],
            &[("X", DataTypeId::Double), ("Y", DataTypeId::Double), ("Z", DataTypeId::Double)],
            move |_| {
                let s = link.state();
                Ok(s.outputs.platform_fk_m.iter().map(|x| mm(*x)).collect())
            },
        );
        let link = self.link.clone();
        self.method(group, "Heartbeat", &[], &[], move |_| {
            link.tell(Request::Heartbeat);
            Ok(Vec::new())
        });
        let published = self.published.clone();
        let inputs = [("Samples", DataTypeId::UInt32)];
        self.method(group, "Step", &inputs, &[("Sample", DataTypeId::UInt64)], move |args| {
            let n = Arguments::new("Step", &inputs, args)
                .and_then(|a| {
                    let n = a.unsigned(0)?;
                    if !published.link.lockstep {
                        return Err((StatusCode::BadInvalidState, "Step: this machine runs on the wall clock, not in lockstep".into()));
                    }
                    if n as u64 > MAX_STEP_SAMPLES {
                        return Err((
                            StatusCode::BadOutOfRange,
                            format!("Step: {n} samples is more than the {MAX_STEP_SAMPLES} one call may grant"),
                        ));
                    }
                    Ok(n)
                })
                .map_err(|(code, reason)| published.refuse(code, reason, true))?;
            // the step runs on the machine's thread; this worker hands its other tasks on
            let reached = waiting(|| published.link.step(n as u64, Duration::from_secs(3600)));
            published.drain();
            match reached {
                Ok(k) => Ok(vec![Variant::UInt64(k)]),
                Err(e) => Err(published.refuse(StatusCode::BadTimeout, format!("Step: {e}"), true)),
            }
        });
    }
}

/// A method's input arguments, checked against its declaration as OPC UA Part 4 (5.11.2)
/// says: too few is BadArgumentsMissing, too many BadTooManyArguments, a wrong type
/// BadTypeMismatch; each refusal names the argument.
struct Arguments<'a> {
    method: &'static str,
    names: Vec<&'static str>,
    args: &'a [Variant],
}

/// A refusal's status code and reason.
type Refused = (StatusCode, String);

impl<'a> Arguments<'a> {
    fn new(method: &'static str, declared: &[(&'static str, DataTypeId)], args: &'a [Variant]) -> Result<Arguments<'a>, Refused> {
        let names: Vec<&'static str> = declared.iter().map(|d| d.0).collect();
        if args.len() < names.len() {
            return Err((
                StatusCode::BadArgumentsMissing,
                format!("{method}: {} of its {} arguments given; missing {}", args.len(), names.len(), names[args.len()..].join(", ")),
            ));
        }
        if args.len() > names.len() {
            return Err((StatusCode::BadTooManyArguments, format!("{method}: {} arguments given, it takes {}", args.len(), names.len())));
        }
        Ok(Arguments { method, names, args })
    }

    fn invalid(&self, reason: String) -> Refused {
        (StatusCode::BadInvalidArgument, format!("{}: {reason}", self.method))
    }

    fn mismatch(&self, k: usize, wanted: &str) -> Refused {
        (StatusCode::BadTypeMismatch, format!("{}: {} must be {wanted}, not {}", self.method, self.names[k], variant_kind(&self.args[k])))
    }

    fn doubles(&self, range: std::ops::Range<usize>) -> Result<Vec<f64>, Refused> {
        range
            .map(|k| match self.args[k] {
                Variant::Double(x) if x.is_finite() => Ok(x),
                Variant::Double(x) => Err(self.invalid(format!("{} is {x}", self.names[k]))),
                _ => Err(self.mismatch(k, "a Double")),
            })
            .collect()
    }

    fn boolean(&self, k: usize) -> Result<bool, Refused> {
        match self.args[k] {
            Variant::Boolean(b) => Ok(b),
            _ => Err(self.mismatch(k, "a Boolean")),
        }
    }

    fn unsigned(&self, k: usize) -> Result<u32, Refused> {
        match self.args[k] {
            Variant::UInt32(n) => Ok(n),
            _ => Err(self.mismatch(k, "a UInt32")),
        }
    }

    fn buffer_mode(&self, k: usize) -> Result<BufferMode, Refused> {
        match self.unsigned(k)? {
            0 => Ok(BufferMode::Aborting),
            1 => Ok(BufferMode::Buffered),
            n => Err((StatusCode::BadOutOfRange, format!("{}: BufferMode {n} is neither 0 (Aborting) nor 1 (Buffered)", self.method))),
        }
    }
}

fn ask(link: &MachineLink, command: GroupCommand) -> Result<u32, (StatusCode, String)> {
    match link.ask(Request::Command(command), Duration::from_secs(5)) {
        Ok(Answer::Accepted(id)) => Ok(id),
        Ok(Answer::Refused(r)) => {
            let code = match r.kind {
                RefusalKind::InvalidState => StatusCode::BadInvalidState,
                RefusalKind::OutOfRange => StatusCode::BadOutOfRange,
                RefusalKind::InvalidArgument => StatusCode::BadInvalidArgument,
                RefusalKind::QueueFull => StatusCode::BadTooManyOperations,
            };
            let reason = if r.reason.starts_with(command.name()) { r.reason } else { format!("{}: {}", command.name(), r.reason) };
            Err((code, reason))
        }
        Err(e) => Err((StatusCode::BadTimeout, e)),
    }
}

/// A variant's type, as a refusal names it.
fn variant_kind(v: &Variant) -> String {
    match v.scalar_type_id() {
        Some(t) => format!("{t:?}"),
        None => "an array or nothing".into(),
    }
}
