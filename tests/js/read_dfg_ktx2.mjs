// Reads fogmap's DFG tables (dfg.ktx2) with ktx-parse and checks them: a
// 2D, one-level, two-channel texture (R16G16_SFLOAT = 83 and R32G32_SFLOAT
// = 103), its descriptor and key/values, the half file's texels equal to
// the float file's rounded to half, and the values what the split sum's
// scale and bias are (0 <= A, B and A + B <= 1; at n.v -> 1 and the least
// roughness A -> 1, B -> 0).
//   node read_dfg_ktx2.mjs HALF.ktx2 FLOAT.ktx2 SIZE
import { readFileSync } from 'node:fs';
import { read } from 'ktx-parse';

const [halfPath, floatPath, sizeArg] = process.argv.slice(2);
const fail = (message) => { console.error(`read_dfg_ktx2: ${message}`); process.exit(1); };
const text = (v) => (typeof v === 'string' ? v : new TextDecoder().decode(v ?? new Uint8Array())).replace(/\0$/, '');
const half = read(new Uint8Array(readFileSync(halfPath)));
const full = read(new Uint8Array(readFileSync(floatPath)));
const size = Number(sizeArg);
if (half.vkFormat !== 83) fail(`${halfPath}: vkFormat ${half.vkFormat}, not 83`);
if (full.vkFormat !== 103) fail(`${floatPath}: vkFormat ${full.vkFormat}, not 103`);
for (const [name, k] of [[halfPath, half], [floatPath, full]]) {
  if (k.faceCount !== 1 || k.levels.length !== 1 || k.pixelWidth !== size || k.pixelHeight !== size || k.pixelDepth !== 0 || k.layerCount !== 0)
    fail(`${name}: ${k.pixelWidth}x${k.pixelHeight}, ${k.faceCount} faces, ${k.levels.length} levels: not one ${size}x${size} 2D level`);
  const dfd = k.dataFormatDescriptor[0];
  if (dfd.colorModel !== 1 || dfd.transferFunction !== 1 || dfd.samples.length !== 2) fail(`${name}: data format descriptor is not linear RG`);
  if (!text(k.keyValue['fogmap:layout']).startsWith('R = A, G = B')) fail(`${name}: fogmap:layout is '${text(k.keyValue['fogmap:layout'])}'`);
}
const toFloat = (h) => {
  const s = h & 0x8000 ? -1 : 1, e = (h >> 10) & 0x1f, m = h & 0x3ff;
  if (e === 0) return s * m * 2 ** -24;
  if (e === 31) return m ? NaN : s * Infinity;
  return s * (1 + m / 1024) * 2 ** (e - 15);
};
const h = half.levels[0].levelData, f = full.levels[0].levelData;
if (h.byteLength !== size * size * 4 || f.byteLength !== size * size * 8) fail(`${h.byteLength} and ${f.byteLength} bytes for ${size}x${size} RG`);
const hv = new DataView(h.buffer, h.byteOffset, h.byteLength), fv = new DataView(f.buffer, f.byteOffset, f.byteLength);
for (let t = 0; t < size * size; ++t) {
  const a = fv.getFloat32(8 * t, true), b = fv.getFloat32(8 * t + 4, true);
  if (!(a >= 0 && b >= 0 && a + b <= 1 + 1e-6)) fail(`texel ${t}: A ${a}, B ${b}`);
  for (let c = 0; c < 2; ++c) {
    const x = toFloat(hv.getUint16(4 * t + 2 * c, true)), y = fv.getFloat32(8 * t + 4 * c, true);
    if (!(Math.abs(x - y) <= Math.max(Math.abs(y) * 2 ** -11, 2 ** -24))) fail(`texel ${t} channel ${c}: half ${x}, float ${y}`);
  }
}
// Row 0 is the least roughness, column size - 1 the largest n.v: a mirror seen head-on.
const corner = size - 1;
const a = fv.getFloat32(8 * corner, true), b = fv.getFloat32(8 * corner + 4, true);
if (!(a > 0.95 && b < 0.01)) fail(`at n.v = 1 - 1/(2 size), least roughness: A ${a}, B ${b}, not near (1, 0)`);
console.log(`read_dfg_ktx2: ${halfPath}: ${size}x${size} RG16F, ${2 * size * size} values equal to ${floatPath}'s; A ${a.toFixed(4)}, B ${b.toFixed(4)} at the mirror corner`);
