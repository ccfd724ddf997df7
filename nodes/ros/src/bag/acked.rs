//! Raw publishers that can wait until their reliable subscribers acknowledged every message
//! (`rcl_publisher_wait_for_all_acked`, DDS's `wait_for_acknowledgments`). A DDS writer that is
//! destroyed stops resending, so a player that exits right after a fast replay loses whatever
//! its subscribers had not yet confirmed. r2r 0.9 keeps the rcl handle of its publishers
//! private and has no such call, so this node is made directly through `r2r_rcl`, the rcl
//! bindings r2r itself is built on; r2r still supplies the message type support and the QoS
//! conversion.
use r2r_rcl as rcl;
use std::ffi::CString;
use std::time::Duration;

/// A publisher of an [`AckedNode`], by index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PublisherId(usize);

/// How waiting for acknowledgements ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Acked {
    /// Every matched reliable subscriber acknowledged every message (a best-effort publisher:
    /// every message was sent).
    All,
    /// The timeout passed first.
    Pending,
    /// The rmw implementation cannot tell.
    Unsupported,
}

/// An rcl context and node of their own with raw (serialized CDR) publishers. rcl reads the
/// process's `--ros-args` (remaps, namespace) as r2r's context does. Not `Send`: rcl's
/// create and destroy calls are not thread safe.
pub struct AckedNode {
    context: Box<rcl::rcl_context_t>,
    node: Box<rcl::rcl_node_t>,
    /// Boxed: rcl keeps pointers to them, so they must not move when the Vec grows.
    #[allow(clippy::vec_box)]
    publishers: Vec<Box<rcl::rcl_publisher_t>>,
}

/// The rcl call's result as r2r's error, clearing rcutils' error state (rcl warns when an
/// error is overwritten).
fn check(ret: rcl::rcl_ret_t) -> Result<(), r2r::Error> {
    if ret == rcl::RCL_RET_OK as i32 {
        return Ok(());
    }
    // SAFETY: resets the thread-local error state rcl set for this failure.
    unsafe { rcl::rcutils_reset_error() };
    Err(r2r::Error::from_rcl_error(ret))
}

fn c_string(s: &str) -> Result<CString, r2r::Error> {
    CString::new(s).map_err(|_| r2r::Error::RCL_RET_INVALID_ARGUMENT)
}

impl AckedNode {
    /// Initialises rcl with the process's arguments and creates node `name` in the root
    /// namespace (a `__ns:=` remap moves it).
    pub fn create(name: &str) -> Result<Self, r2r::Error> {
        let args = std::env::args()
            .map(|a| c_string(&a))
            .collect::<Result<Vec<_>, _>>()?;
        let argv: Vec<*const std::os::raw::c_char> = args.iter().map(|a| a.as_ptr()).collect();
        let argc = std::os::raw::c_int::try_from(argv.len())
            .map_err(|_| r2r::Error::RCL_RET_INVALID_ARGUMENT)?;
        let (c_name, c_ns) = (c_string(name)?, c_string("")?);
        // SAFETY: plain rcl initialisation; every pointer passed outlives the call, and the
        // context and node are boxed so the addresses rcl keeps stay valid until Drop.
        unsafe {
            let mut context = Box::new(rcl::rcl_get_zero_initialized_context());
            let mut init_options = rcl::rcl_get_zero_initialized_init_options();
            check(rcl::rcl_init_options_init(
                &mut init_options,
                rcl::rcutils_get_default_allocator(),
            ))?;
            let ret = rcl::rcl_init(argc, argv.as_ptr(), &init_options, context.as_mut());
            check(rcl::rcl_init_options_fini(&mut init_options))?;
            check(ret)?;
            let mut node = Box::new(rcl::rcl_get_zero_initialized_node());
            let options = rcl::rcl_node_get_default_options();
            let ret = rcl::rcl_node_init(
                node.as_mut(),
                c_name.as_ptr(),
                c_ns.as_ptr(),
                context.as_mut(),
                &options,
            );
            if let Err(e) = check(ret) {
                rcl::rcl_shutdown(context.as_mut());
                rcl::rcl_context_fini(context.as_mut());
                return Err(e);
            }
            Ok(AckedNode {
                context,
                node,
                publishers: Vec::new(),
            })
        }
    }

    /// A publisher of `type_name` (`pkg/msg/Type`, from the prefix this was built against)
    /// on `topic`.
    pub fn create_publisher(
        &mut self,
        topic: &str,
        type_name: &str,
        qos: r2r::QosProfile,
    ) -> Result<PublisherId, r2r::Error> {
        let ts = r2r::WrappedNativeMsgUntyped::new_from(type_name)?.ts;
        let c_topic = c_string(topic)?;
        // SAFETY: the node is valid until Drop; the type support is static.
        unsafe {
            let mut publisher = Box::new(rcl::rcl_get_zero_initialized_publisher());
            let mut options = rcl::rcl_publisher_get_default_options();
            options.qos = qos.into();
            check(rcl::rcl_publisher_init(
                publisher.as_mut(),
                self.node.as_ref(),
                ts,
                c_topic.as_ptr(),
                &options,
            ))?;
            self.publishers.push(publisher);
        }
        Ok(PublisherId(self.publishers.len() - 1))
    }

    /// Publishes one serialized (CDR) message as it is.
    pub fn publish_raw(&self, id: PublisherId, data: &[u8]) -> Result<(), r2r::Error> {
        // SAFETY: rcl only reads the buffer, during the call; the allocator is never used.
        unsafe {
            let message = rcl::rcl_serialized_message_t {
                buffer: data.as_ptr() as *mut u8,
                buffer_length: data.len(),
                buffer_capacity: data.len(),
                allocator: rcl::rcutils_get_default_allocator(),
            };
            check(rcl::rcl_publish_serialized_message(
                self.publishers[id.0].as_ref(),
                &message,
                std::ptr::null_mut(),
            ))
        }
    }

    /// Subscriptions matched in other processes (or other contexts).
    pub fn subscription_count(&self, id: PublisherId) -> Result<usize, r2r::Error> {
        let mut n = 0usize;
        // SAFETY: the publisher is valid until Drop.
        check(unsafe {
            rcl::rcl_publisher_get_subscription_count(self.publishers[id.0].as_ref(), &mut n)
        })?;
        Ok(n)
    }

    /// Blocks until every subscriber matched now acknowledged everything `id` published, or
    /// `timeout` passed.
    pub fn wait_for_all_acked(
        &self,
        id: PublisherId,
        timeout: Duration,
    ) -> Result<Acked, r2r::Error> {
        let ns = i64::try_from(timeout.as_nanos()).unwrap_or(i64::MAX);
        // SAFETY: the publisher is valid until Drop.
        let ret =
            unsafe { rcl::rcl_publisher_wait_for_all_acked(self.publishers[id.0].as_ref(), ns) };
        if ret == rcl::RCL_RET_TIMEOUT as i32 {
            check(ret).ok();
            Ok(Acked::Pending)
        } else if ret == rcl::RCL_RET_UNSUPPORTED as i32 {
            check(ret).ok();
            Ok(Acked::Unsupported)
        } else {
            check(ret).map(|()| Acked::All)
        }
    }
}

impl Drop for AckedNode {
    fn drop(&mut self) {
        // SAFETY: each handle was initialised by this node and is finalised once, publishers
        // before their node, the node before its context. A failure cannot be acted on here,
        // so its error state is cleared.
        unsafe {
            for p in &mut self.publishers {
                rcl::rcl_publisher_fini(p.as_mut(), self.node.as_mut());
            }
            rcl::rcl_node_fini(self.node.as_mut());
            rcl::rcl_shutdown(self.context.as_mut());
            rcl::rcl_context_fini(self.context.as_mut());
            rcl::rcutils_reset_error();
        }
    }
}
