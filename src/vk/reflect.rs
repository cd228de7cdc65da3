//! Just enough SPIR-V reflection to check that a `#[repr(C)]` struct shared
//! with GLSL has the layout the shader compiler gave its block: the byte
//! offsets of each member (OpMemberDecorate … Offset) of the struct type
//! named by OpName.
use std::collections::HashMap;

const OP_NAME: u32 = 5;
const OP_MEMBER_DECORATE: u32 = 72;
const DECORATION_OFFSET: u32 = 35;

fn literal_string(words: &[u32]) -> String {
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).take_while(|&b| b != 0).collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Member offsets of the struct (block) type named `name`, in member order;
/// None if no such type is in the module.
pub fn member_offsets(spirv: &[u32], name: &str) -> Option<Vec<u32>> {
    let mut names: HashMap<u32, String> = HashMap::new();
    let mut offsets: HashMap<u32, Vec<(u32, u32)>> = HashMap::new();
    let mut i = 5; // skip the header
    while i < spirv.len() {
        let (count, opcode) = ((spirv[i] >> 16) as usize, spirv[i] & 0xffff);
        if count == 0 || i + count > spirv.len() {
            break;
        }
        let ops = &spirv[i + 1..i + count];
        match opcode {
            OP_NAME if !ops.is_empty() => {
                names.insert(ops[0], literal_string(&ops[1..]));
            }
            OP_MEMBER_DECORATE if ops.len() >= 4 && ops[2] == DECORATION_OFFSET => {
                offsets.entry(ops[0]).or_default().push((ops[1], ops[3]));
            }
            _ => {}
        }
        i += count;
    }
    let id = names.iter().find(|(id, n)| n.as_str() == name && offsets.contains_key(id)).map(|(id, _)| *id)?;
    let mut members = offsets.remove(&id)?;
    members.sort();
    Some(members.into_iter().map(|(_, o)| o).collect())
}
